/* Proves the AprilTag library links and detects, and measures its corner pixel
 * convention (settings of the library's own test suite: tag36h11, quad_decimate 1,
 * refine_edges 0; images decoded through our OpenCV bridge, capture/poise/image.h).
 *
 * 1. Convention, absolutely: the tag36h11 id 0 bitmap (apriltag-imgs, one pixel
 *    per code cell) is scaled 24x with hard edges into a white canvas, so the black
 *    square's outer corners lie exactly on pixel boundaries (76 and 268). With
 *    (0,0) = top-left corner of the first pixel the detector must report 76.0 and
 *    268.0; with (0,0) = centre of the first pixel it would report 75.5 / 267.5.
 * 2. Real photo: the NASA Swarmathon arena photo must give the 12 reference
 *    detections of the library's test suite (made with AprilTag >= 3.4.3, (0,0) =
 *    top-left corner of the first pixel). Measured here with Debian's 3.3.0: mean
 *    offset (ours - reference) below 0.001 px on both axes, 11 tags within 0.002
 *    px, one tag (centre x = 409) 0.11 px off; decoding the JPEG with the library's own
 *    pjpeg decoder gives the same 0.11 px, so it is a detector difference between
 *    3.3 and 3.4.3, not our decoder. The checks below allow exactly that. */
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "poise/image.h"

static void centre(const double c[4][2], double out[2]) {
    out[0] = 0.25 * (c[0][0] + c[1][0] + c[2][0] + c[3][0]);
    out[1] = 0.25 * (c[0][1] + c[1][1] + c[2][1] + c[3][1]);
}

/* A detector configured like the library's test suite; free with
 * apriltag_detector_destroy (the family separately). */
static apriltag_detector_t *make_detector(apriltag_family_t *family) {
    apriltag_detector_t *td = apriltag_detector_create();
    apriltag_detector_add_family(td, family);
    td->quad_decimate = 1.0f;
    td->refine_edges = 0;
    td->nthreads = 1;
    return td;
}

static zarray_t *detect(apriltag_detector_t *td, const poise_image *img) {
    /* image_u8_t has const size fields: initialise it, do not assign. */
    image_u8_t im = {
        .width = img->width, .height = img->height, .stride = img->stride, .buf = img->data};
    return apriltag_detector_detect(td, &im);
}

/* Part 1: corner convention on a synthetic, pixel-aligned tag. */
static void check_synthetic_convention(const char *data, apriltag_family_t *family) {
    const char *png = check_path(data, "apriltag-imgs/tag36h11/tag36_11_00000.png");
    poise_image bits;
    poise_error err;
    int rc = poise_image_load_gray(png, &bits, &err);
    CHECK(rc == 0, "load %s: %s", png, err.message);
    if (rc) return;
    CHECK(bits.width == 10 && bits.height == 10, "tag bitmap %dx%d, expected 10x10", bits.width,
          bits.height);

    const int scale = 24, margin = 52;
    poise_image img = {.width = bits.width * scale + 2 * margin,
                       .height = bits.height * scale + 2 * margin};
    img.stride = img.width;
    img.data = malloc((size_t)img.stride * img.height);
    memset(img.data, 255, (size_t)img.stride * img.height);
    for (int y = 0; y < bits.height * scale; y++)
        for (int x = 0; x < bits.width * scale; x++)
            img.data[(y + margin) * img.stride + x + margin] =
                bits.data[(y / scale) * bits.stride + x / scale];

    apriltag_detector_t *td = make_detector(family);
    zarray_t *dets = detect(td, &img);
    CHECK(zarray_size(dets) == 1, "synthetic tag: %d detections, expected 1", zarray_size(dets));
    if (zarray_size(dets) == 1) {
        apriltag_detection_t *det;
        zarray_get(dets, 0, &det);
        CHECK(det->id == 0, "synthetic tag: id %d, expected 0", det->id);
        /* The black square spans code cells 1..9: pixel boundaries lo and hi. */
        const double lo = margin + scale, hi = margin + 9 * scale;
        double worst = 0, sum = 0;
        for (int k = 0; k < 4; k++) {
            for (int a = 0; a < 2; a++) {
                double v = det->p[k][a];
                double want = fabs(v - lo) < fabs(v - hi) ? lo : hi;
                sum += v - want;
                if (fabs(v - want) > worst) worst = fabs(v - want);
            }
        }
        check_note("synthetic tag: corners vs pixel boundaries %.0f/%.0f: mean %+.4f px, max "
                   "|error| %.4f px",
                   lo, hi, sum / 8, worst);
        check_note("AprilTag (Debian 3.3) convention: (0,0) = top-left corner of the first "
                   "pixel; OpenCV pixel-centre coordinates = AprilTag - 0.5");
        CHECK_NEAR(worst, 0.0, 0.05, "synthetic corner vs pixel boundary (px)");
    }
    apriltag_detections_destroy(dets);
    apriltag_detector_destroy(td);
    free(img.data);
    poise_image_free(&bits);
}

/* Part 2: the library's reference detections on a real photo. */
static void check_reference_photo(const char *data, apriltag_family_t *family) {
    const char *jpg = check_path(data, "apriltag/test/data/33369213973_9d9bb4cc96_c.jpg");
    const char *txt = check_path(data, "apriltag/test/data/33369213973_9d9bb4cc96_c.txt");
    check_ref_tag refs[CHECK_MAX_REF];
    int nref = check_read_tag_reference(txt, refs, CHECK_MAX_REF);
    CHECK(nref == 12, "reference %s: expected 12 detections, read %d", txt, nref);
    if (nref <= 0) return;

    poise_image img;
    poise_error err;
    int rc = poise_image_load_gray(jpg, &img, &err);
    CHECK(rc == 0, "load %s: %s", jpg, err.message);
    if (rc) return;
    check_note("photo %dx%d", img.width, img.height);

    apriltag_detector_t *td = make_detector(family);
    zarray_t *dets = detect(td, &img);
    int ndet = zarray_size(dets);
    CHECK(ndet == nref, "detections: %d, reference: %d", ndet, nref);
    check_note("detected %d tags (reference %d)", ndet, nref);

    /* Match each detection to the reference tag with the nearest centre (the
     * detector's output order is not part of its contract). */
    double sum_dx = 0, sum_dy = 0, worst = 0;
    int nmatched = 0, nexact = 0;
    int hits[CHECK_MAX_REF] = {0};
    for (int i = 0; i < ndet; i++) {
        apriltag_detection_t *det;
        zarray_get(dets, i, &det);
        CHECK(det->id == 0, "detection %d: id %d, expected 0", i, det->id);
        double ours[4][2], co[2];
        for (int k = 0; k < 4; k++)
            ours[k][0] = det->p[k][0], ours[k][1] = det->p[k][1];
        centre(ours, co);
        int best = -1;
        double best_d = INFINITY;
        for (int r = 0; r < nref; r++) {
            double cr[2];
            centre(refs[r].c, cr);
            double d = hypot(co[0] - cr[0], co[1] - cr[1]);
            if (d < best_d) best_d = d, best = r;
        }
        CHECK(best_d < 2.0, "detection %d at (%.2f, %.2f): no reference tag within 2 px", i, co[0],
              co[1]);
        if (best_d >= 2.0) continue;
        hits[best]++;
        double tag_worst = 0;
        for (int k = 0; k < 4; k++) {
            double ex = ours[k][0] - refs[best].c[k][0], ey = ours[k][1] - refs[best].c[k][1];
            sum_dx += ex, sum_dy += ey;
            if (hypot(ex, ey) > tag_worst) tag_worst = hypot(ex, ey);
        }
        check_note("tag at (%.1f, %.1f): max corner error %.4f px", co[0], co[1], tag_worst);
        if (tag_worst > worst) worst = tag_worst;
        nexact += tag_worst < 0.01;
        nmatched++;
    }
    for (int r = 0; r < nref; r++)
        CHECK(hits[r] == 1, "reference tag %d matched %d times", r, hits[r]);

    if (nmatched > 0) {
        double dx = sum_dx / (4.0 * nmatched), dy = sum_dy / (4.0 * nmatched);
        check_note("photo: mean corner offset (ours - reference) = (%+.4f, %+.4f) px", dx, dy);
        check_note("photo: %d of %d tags within 0.01 px, worst corner %.4f px", nexact, nmatched,
                   worst);
        /* Same origin as the >= 3.4.3 reference: no half-pixel shift. */
        CHECK_NEAR(dx, 0.0, 0.01, "mean x offset (px)");
        CHECK_NEAR(dy, 0.0, 0.01, "mean y offset (px)");
        CHECK(nexact >= nref - 1, "%d tags agree within 0.01 px, expected at least %d", nexact,
              nref - 1);
        CHECK_NEAR(worst, 0.0, 0.15, "worst corner error (px)");
    }
    apriltag_detections_destroy(dets);
    apriltag_detector_destroy(td);
    poise_image_free(&img);
}

int main(void) {
    const char *data = check_env("POISE_DATA");
    apriltag_family_t *family = tag36h11_create();
    check_synthetic_convention(data, family);
    check_reference_photo(data, family);
    tag36h11_destroy(family);
    return check_done();
}
