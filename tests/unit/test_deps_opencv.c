/* Proves OpenCV links and decodes/encodes through our C bridge
 * (capture/poise/image.h): a PNG with known content (the tag36h11 id 0 bitmap: a
 * white 1-pixel border around a black square), a real JPEG photo (OpenCV's
 * left01.jpg chessboard, 640x480), a lossless PNG save + reload that must return
 * the same bytes, and a missing file that must fail naming the file. */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "poise/image.h"

int main(void) {
    const char *data = check_env("POISE_DATA");
    const char *tmp = check_env("POISE_TMP");
    poise_error err;
    check_note("OpenCV %s", poise_opencv_version());

    /* Known content: row 0 and column 0 are the white border, (1,1) is the black
     * square's corner cell. */
    poise_image tag;
    const char *png = check_path(data, "apriltag-imgs/tag36h11/tag36_11_00000.png");
    int rc = poise_image_load_gray(png, &tag, &err);
    CHECK(rc == 0, "load %s: %s", png, err.message);
    if (rc == 0) {
        CHECK(tag.width == 10 && tag.height == 10, "tag bitmap %dx%d", tag.width, tag.height);
        int border_white = 1;
        for (int i = 0; i < 10; i++) {
            border_white &= tag.data[i] == 255 && tag.data[i * tag.stride] == 255;
            border_white &=
                tag.data[9 * tag.stride + i] == 255 && tag.data[i * tag.stride + 9] == 255;
        }
        CHECK(border_white, "the 1-pixel border of the tag bitmap is not all white");
        CHECK(tag.data[tag.stride + 1] == 0, "pixel (1,1) = %d, expected 0 (black)",
              tag.data[tag.stride + 1]);
        poise_image_free(&tag);
    }

    /* A real JPEG, saved losslessly and read back. */
    poise_image photo, again;
    const char *jpg = check_path(data, "opencv-chessboard/data/left01.jpg");
    rc = poise_image_load_gray(jpg, &photo, &err);
    CHECK(rc == 0, "load %s: %s", jpg, err.message);
    if (rc == 0) {
        CHECK(photo.width == 640 && photo.height == 480, "left01.jpg is %dx%d, expected 640x480",
              photo.width, photo.height);
        long sum = 0;
        int lo = 255, hi = 0;
        for (int y = 0; y < photo.height; y++)
            for (int x = 0; x < photo.width; x++) {
                int v = photo.data[y * photo.stride + x];
                sum += v;
                lo = v < lo ? v : lo, hi = v > hi ? v : hi;
            }
        double mean = (double)sum / ((double)photo.width * photo.height);
        check_note("left01.jpg: %dx%d, grey mean %.2f, range %d..%d", photo.width, photo.height,
                   mean, lo, hi);
        /* A chessboard photo: dark and bright squares both present. */
        CHECK(lo < 40 && hi > 200, "grey range %d..%d is not a chessboard's", lo, hi);

        const char *out = check_path(tmp, "test_deps_opencv.png");
        rc = poise_image_save_gray(out, &photo, &err);
        CHECK(rc == 0, "save %s: %s", out, err.message);
        rc = poise_image_load_gray(out, &again, &err);
        CHECK(rc == 0, "reload %s: %s", out, err.message);
        if (rc == 0) {
            int same = again.width == photo.width && again.height == photo.height;
            for (int y = 0; same && y < photo.height; y++)
                same = memcmp(again.data + y * again.stride, photo.data + y * photo.stride,
                              (size_t)photo.width) == 0;
            CHECK(same, "PNG round trip changed the pixels");
            poise_image_free(&again);
        }
        unlink(out);
        poise_image_free(&photo);
    }

    /* A missing file fails and the message names it. */
    const char *missing = check_path(tmp, "no-such-image.png");
    rc = poise_image_load_gray(missing, &photo, &err);
    CHECK(rc != 0, "loading a missing file succeeded");
    CHECK(strstr(err.message, "no-such-image.png") != NULL, "error does not name the file: %s",
          err.message);
    check_note("missing file: %s", err.message);
    return check_done();
}
