/* AprilTag wrapper (capture/poise/tags.h) on real photos and on pixel-exact
 * synthetic tags. Checks:
 * 1. apriltag/test/data photos (37 reference detections, made with quad_decimate 1,
 *    refine_edges 0, (0,0) = top-left corner of the first pixel): every reference
 *    tag found with the same id and all four corners within 0.25 px after the
 *    convention shift (ours are OpenCV pixel centres: reference = ours + 0.5).
 * 2. AprilTags.jl tagtest.jpg at decimate 2: ids 5, 6, 9 with centres within 0.5 px
 *    of the published values.
 * 3. Pixel-exact synthetic tag at the default settings (decimate 2, refine 1): the
 *    black square's corners at pixel boundaries b land at b - 0.5 (pixel centres),
 *    in AprilTag order (bottom-left, bottom-right, top-right, top-left).
 * 4. Region detection: the same corners as the whole-frame pass, offset back.
 * 5. Bad options are refused with a message naming them. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "poise/tags.h"

static void ref_centre(const double c[4][2], double out[2]) {
    out[0] = 0.25 * (c[0][0] + c[1][0] + c[2][0] + c[3][0]);
    out[1] = 0.25 * (c[0][1] + c[1][1] + c[2][1] + c[3][1]);
}

static void check_reference_photo(const char *data, const char *stem, int expect) {
    char jpg[512], txt[512];
    snprintf(jpg, sizeof jpg, "%s/apriltag/test/data/%s.jpg", data, stem);
    snprintf(txt, sizeof txt, "%s/apriltag/test/data/%s.txt", data, stem);
    check_ref_tag refs[CHECK_MAX_REF];
    int nref = check_read_tag_reference(txt, refs, CHECK_MAX_REF);
    CHECK(nref == expect, "%s: %d reference detections, expected %d", txt, nref, expect);
    if (nref <= 0) return;

    poise_image img;
    poise_error err;
    if (poise_image_load_gray(jpg, &img, &err)) {
        CHECK(0, "%s", err.message);
        return;
    }
    poise_tag_options o;
    poise_tag_options_default(&o);
    o.decimate = 1.0, o.refine_edges = 0; /* the reference's settings */
    poise_tag_detector *det;
    CHECK(poise_tag_detector_create(&o, &det, &err) == 0, "create: %s", err.message);
    poise_tag_list list = {0};
    CHECK(poise_tag_detect(det, &img, &list, &err) == 0, "detect: %s", err.message);

    int found = 0;
    double worst = 0, sum_dx = 0, sum_dy = 0;
    for (int r = 0; r < nref; r++) {
        double cr[2];
        ref_centre(refs[r].c, cr);
        const poise_tag_detection *best = NULL;
        double best_d = INFINITY;
        for (size_t i = 0; i < list.count; i++) {
            double d =
                hypot(list.items[i].centre[0] + 0.5 - cr[0], list.items[i].centre[1] + 0.5 - cr[1]);
            if (d < best_d) best_d = d, best = &list.items[i];
        }
        if (!best || best_d > 2.0) {
            CHECK(0, "%s: reference tag %d at (%.1f, %.1f) not found", stem, r, cr[0], cr[1]);
            continue;
        }
        CHECK(best->id == refs[r].id, "%s: tag at (%.1f, %.1f): id %d, reference %d", stem, cr[0],
              cr[1], best->id, refs[r].id);
        double tag_worst = 0;
        for (int k = 0; k < 4; k++) {
            double ex = best->corners[k][0] + 0.5 - refs[r].c[k][0];
            double ey = best->corners[k][1] + 0.5 - refs[r].c[k][1];
            sum_dx += ex, sum_dy += ey;
            tag_worst = fmax(tag_worst, hypot(ex, ey));
        }
        CHECK(tag_worst <= 0.25, "%s: tag at (%.1f, %.1f): corner error %.3f px > 0.25", stem,
              cr[0], cr[1], tag_worst);
        worst = fmax(worst, tag_worst);
        found++;
    }
    check_note("%s: %d/%d reference tags found (%zu detections), worst corner %.4f px, mean "
               "offset (%+.4f, %+.4f) px after the +0.5 shift",
               stem, found, nref, list.count, worst, sum_dx / (4.0 * (found ? found : 1)),
               sum_dy / (4.0 * (found ? found : 1)));
    CHECK(found == nref, "%s: found %d of %d", stem, found, nref);
    poise_tag_list_free(&list);
    poise_tag_detector_free(det);
    poise_image_free(&img);
}

static void check_tagtest(const char *data) {
    const char *jpg = check_path(data, "apriltags-jl/data/tagtest.jpg");
    static const struct {
        int id;
        double x, y;
    } want[3] = {{5, 176.1, 404.5}, {6, 216.1, 134.0}, {9, 130.1, 412.0}};
    poise_image img;
    poise_error err;
    if (poise_image_load_gray(jpg, &img, &err)) {
        CHECK(0, "%s", err.message);
        return;
    }
    poise_tag_options o;
    poise_tag_options_default(&o); /* decimate 2, as the published values */
    poise_tag_detector *det;
    CHECK(poise_tag_detector_create(&o, &det, &err) == 0, "create: %s", err.message);
    poise_tag_list list = {0};
    CHECK(poise_tag_detect(det, &img, &list, &err) == 0, "detect: %s", err.message);
    CHECK(list.count == 3, "tagtest.jpg: %zu detections, expected 3", list.count);
    for (int w = 0; w < 3; w++) {
        int hit = 0;
        for (size_t i = 0; i < list.count; i++) {
            const poise_tag_detection *t = &list.items[i];
            if (t->id != want[w].id) continue;
            hit = 1;
            /* AprilTags.jl reports the library's coordinates: compare with +0.5. */
            double d = hypot(t->centre[0] + 0.5 - want[w].x, t->centre[1] + 0.5 - want[w].y);
            check_note("tagtest.jpg id %d: centre (%.2f, %.2f) (library convention), published "
                       "(%.1f, %.1f): %.3f px",
                       t->id, t->centre[0] + 0.5, t->centre[1] + 0.5, want[w].x, want[w].y, d);
            CHECK(d <= 0.5, "tagtest.jpg id %d centre off by %.3f px", t->id, d);
        }
        CHECK(hit, "tagtest.jpg: id %d not found", want[w].id);
    }
    poise_tag_list_free(&list);
    poise_tag_detector_free(det);
    poise_image_free(&img);
}

/* A tag bitmap scaled `scale` times with hard edges at (margin, margin). */
static poise_image render_tag(const poise_image *bits, int scale, int margin, int canvas) {
    poise_image img = {.width = canvas, .height = canvas, .stride = canvas};
    img.data = malloc((size_t)canvas * canvas);
    memset(img.data, 255, (size_t)canvas * canvas);
    for (int y = 0; y < bits->height * scale; y++)
        for (int x = 0; x < bits->width * scale; x++)
            img.data[(y + margin) * canvas + x + margin] =
                bits->data[(y / scale) * bits->stride + x / scale];
    return img;
}

static void check_synthetic_convention(void) {
    poise_image bits;
    poise_error err;
    int black = 0;
    CHECK(poise_tag_bitmap("tag36h11", 7, &bits, &black, &err) == 0, "bitmap: %s", err.message);
    CHECK(bits.width == 10 && black == 8, "tag36h11 bitmap %dx%d, black %d", bits.width,
          bits.height, black);
    const int scale = 20, margin = 61, canvas = 360;
    poise_image img = render_tag(&bits, scale, margin, canvas);
    const double lo = margin + scale - 0.5, hi = margin + 9 * scale - 0.5; /* pixel centres */
    /* Expected AprilTag order: bottom-left, bottom-right, top-right, top-left. */
    const double want[4][2] = {{lo, hi}, {hi, hi}, {hi, lo}, {lo, lo}};

    poise_tag_options o;
    poise_tag_options_default(&o);
    poise_tag_detector *det;
    /* Exact settings first (decimate 1, no edge refinement): corners land on the
     * pixel-centre prediction; then the defaults, whose edge refinement (AprilTag
     * 3.3) has a measured bias of up to ~0.2 px on perfectly hard edges. */
    o.decimate = 1, o.refine_edges = 0;
    CHECK(poise_tag_detector_create(&o, &det, &err) == 0, "create: %s", err.message);
    poise_tag_list exact = {0};
    CHECK(poise_tag_detect(det, &img, &exact, &err) == 0, "detect: %s", err.message);
    CHECK(exact.count == 1 && exact.items[0].id == 7, "synthetic: %zu detections", exact.count);
    if (exact.count == 1) {
        double worst = 0;
        for (int k = 0; k < 4; k++)
            worst = fmax(worst, hypot(exact.items[0].corners[k][0] - want[k][0],
                                      exact.items[0].corners[k][1] - want[k][1]));
        check_note("synthetic tag36h11, decimate 1, refine off: worst corner %.4f px from the "
                   "pixel-centre prediction (order BL, BR, TR, TL)",
                   worst);
        CHECK_NEAR(worst, 0.0, 0.05, "synthetic corner error, exact settings (px)");
    }
    poise_tag_list_free(&exact);
    poise_tag_detector_free(det);

    poise_tag_options_default(&o);
    CHECK(poise_tag_detector_create(&o, &det, &err) == 0, "create: %s", err.message);
    poise_tag_list full = {0}, roi = {0};
    CHECK(poise_tag_detect(det, &img, &full, &err) == 0, "detect: %s", err.message);
    CHECK(full.count == 1 && full.items[0].id == 7, "synthetic: %zu detections", full.count);
    if (full.count == 1) {
        double worst = 0;
        for (int k = 0; k < 4; k++)
            worst = fmax(worst, hypot(full.items[0].corners[k][0] - want[k][0],
                                      full.items[0].corners[k][1] - want[k][1]));
        check_note("synthetic tag36h11, defaults (decimate 2, refine on): worst corner %.4f px",
                   worst);
        CHECK_NEAR(worst, 0.0, 0.25, "synthetic corner error, defaults (px)");
        CHECK(full.items[0].hamming == 0, "hamming %d", full.items[0].hamming);
    }
    /* Region pass: offset by an odd amount so the decimation grid differs. */
    CHECK(poise_tag_detect_region(det, &img, 37, 41, 300, 300, &roi, &err) == 0, "region: %s",
          err.message);
    CHECK(roi.count == 1, "region: %zu detections", roi.count);
    if (roi.count == 1 && full.count == 1) {
        double worst = 0;
        for (int k = 0; k < 4; k++)
            worst = fmax(worst, hypot(roi.items[0].corners[k][0] - full.items[0].corners[k][0],
                                      roi.items[0].corners[k][1] - full.items[0].corners[k][1]));
        check_note("region vs whole frame: worst corner difference %.4f px", worst);
        CHECK_NEAR(worst, 0.0, 0.1, "region corner difference (px)");
    }
    /* A region that misses the tag finds nothing; a degenerate one is fine. */
    poise_tag_list none = {0};
    CHECK(poise_tag_detect_region(det, &img, 0, 0, 60, 60, &none, &err) == 0, "empty region");
    CHECK(poise_tag_detect_region(det, &img, 500, 500, 10, 10, &none, &err) == 0, "outside");
    CHECK(none.count == 0, "empty region: %zu detections", none.count);
    poise_tag_list_free(&none);
    poise_tag_list_free(&full);
    poise_tag_list_free(&roi);
    poise_tag_detector_free(det);
    poise_image_free(&img);
    poise_image_free(&bits);
}

static void check_bad_options(void) {
    poise_tag_options o;
    poise_tag_detector *det;
    poise_error err;
    poise_tag_options_default(&o);
    o.family = "tag99h1";
    CHECK(poise_tag_detector_create(&o, &det, &err) != 0 && det == NULL, "unknown family");
    CHECK(strstr(err.message, "tag99h1") && strstr(err.message, "tag36h11"), "message: %s",
          err.message);
    poise_tag_options_default(&o);
    o.decimate = 0.5;
    CHECK(poise_tag_detector_create(&o, &det, &err) != 0, "decimate 0.5 refused");
    CHECK(strstr(err.message, "decimate") != NULL, "message: %s", err.message);
    CHECK(poise_tag_family_size("tag36h11") == 587, "tag36h11 size %d",
          poise_tag_family_size("tag36h11"));
    CHECK(poise_tag_family_size("tag16h5") == 30, "tag16h5 size");
    poise_image bits;
    CHECK(poise_tag_bitmap("tag16h5", 30, &bits, NULL, &err) != 0, "id 30 outside tag16h5");
}

int main(void) {
    const char *data = check_env("POISE_DATA");
    check_reference_photo(data, "33369213973_9d9bb4cc96_c", 12);
    check_reference_photo(data, "34085369442_304b6bafd9_c", 25);
    check_tagtest(data);
    check_synthetic_convention();
    check_bad_options();
    return check_done();
}
