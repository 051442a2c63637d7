/* Rendered tags are real tags (data-synthetic/render.h checked with the AprilTag 3.3
 * detector, tag36h11, quad_decimate 1, refine_edges 1):
 * - recall: >= 98% of the tags whose projected side (shortest edge of the projected black
 *   square) is >= 40 px and whose `visible` is >= 0.9 are detected with the right id (the
 *   misses are tags whose border is partly occluded or cut by the image edge);
 * - median corner error <= 0.3 px against poise_tag_corners_px (the truth: projection of
 *   the black square's 3-D corners, AprilTag order, OpenCV pixel-centre convention),
 *   after converting the detector's corners to that convention;
 * - the convention itself, measured: detector minus truth is +0.5 px on both axes
 *   (AprilTag 3.3 puts (0,0) at the top-left corner of the first pixel, OpenCV at its
 *   centre; tests/unit/test_deps_apriltag.c finds the same on a pixel-aligned bitmap);
 * - the corner order: detection corner k matches truth corner k (a rotated or mirrored
 *   order would give errors of the tag's size).
 * Scene: the canonical body in 12 varied poses with 26 tags (7-10 cm) on its capsules, four
 * 1280x720 cameras 1.5-2.1 m away with radial/tangential distortion, 2x supersampling. */
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "render.h"

#define MAX_TAGS 32
#define MAX_ERR 20000

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static uint64_t rng = 88172645463325252ull;
static double urand(double lo, double hi) {
    rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17;
    return lo + (hi - lo) * ((rng >> 11) * (1.0 / 9007199254740992.0));
}

/* Tags spread over the capsules like a suit: front and back of the trunk and head, fronts
 * of the limbs, sides of the thighs and shanks (apart along the axis so plates never
 * overlap). */
static int make_tags(const poise_body *body, poise_render_tag *tags) {
    poise_capsule caps[POISE_CAPSULE_MAX];
    int nc = poise_body_capsules(body, caps), n = 0;
    for (int i = 0; i < nc && n < MAX_TAGS; i++) {
        int seg = caps[i].segment, j = caps[i].joint;
        double along[2] = {0.5, 0.5}, around[2] = {0, POISE_PI};
        int na = 1;
        if (seg == POISE_SEG_THORAX && j == POISE_CHEST)
            na = 2;
        else if (seg == POISE_SEG_PELVIS || seg == POISE_SEG_ABDOMEN || j == POISE_HEAD)
            na = 2;
        else if (seg == POISE_SEG_THIGH_L || seg == POISE_SEG_THIGH_R || seg == POISE_SEG_SHANK_L ||
                 seg == POISE_SEG_SHANK_R) {
            na = 2, along[0] = 0.3, along[1] = 0.75;
            around[1] =
                seg == POISE_SEG_THIGH_L || seg == POISE_SEG_SHANK_L ? POISE_PI / 2 : -POISE_PI / 2;
        } else if (seg == POISE_SEG_HAND_L || seg == POISE_SEG_HAND_R || seg == POISE_SEG_FOOT_L ||
                   seg == POISE_SEG_FOOT_R || j == POISE_COLLAR_L || j == POISE_COLLAR_R ||
                   j == POISE_NECK)
            na = 0; /* too small for an 8 cm tag */
        for (int a = 0; a < na && n < MAX_TAGS; a++) {
            poise_render_tag *t = &tags[n];
            t->id = 3 * n + 1;
            t->joint = j;
            int big = seg == POISE_SEG_THORAX || seg == POISE_SEG_PELVIS;
            t->size = big ? 0.10 : 0.07;
            t->backing = big ? 0.015 : 0.01;
            t->pose = poise_capsule_surface_pose(&caps[i], along[a], around[a], 0.3 * a, 0.002);
            n++;
        }
    }
    return n;
}

static void random_pose(const poise_body *body, poise_pose *pose, double heading) {
    poise_pose_rest(body, pose);
    for (int d = 0; d < POISE_ANGLE_COUNT; d++) {
        double lo, hi;
        poise_dof_limits(d + 6, &lo, &hi);
        double a = urand(-0.25, 0.25);
        pose->angle[d] = a < lo ? lo : a > hi ? hi : a;
    }
    pose->root_rot = poise_quat_about(1, heading);
}

static apriltag_detector_t *make_detector(apriltag_family_t *family, float decimate) {
    apriltag_detector_t *td = apriltag_detector_create();
    apriltag_detector_add_family(td, family);
    td->quad_decimate = decimate;
    td->refine_edges = 1;
    td->nthreads = 1;
    return td;
}

typedef struct stats {
    int eligible, found, false_ids;
    int nerr;
    double err[MAX_ERR];
    double sum_dx, sum_dy;
    int nconv;
} stats;

static void run(float decimate, double noise, stats *st) {
    memset(st, 0, sizeof *st);
    poise_error err;
    poise_body body;
    poise_body_init(&body, 1.72, &err);
    poise_render_tag tags[MAX_TAGS];
    int ntags = make_tags(&body, tags);
    poise_render_options opt;
    poise_render_options_default(&opt);
    opt.noise_sigma = noise;
    poise_renderer *r = NULL;
    CHECK(poise_renderer_create(&opt, &r, &err) == 0, "create: %s", err.message);
    if (!r) return;
    apriltag_family_t *family = tag36h11_create();
    apriltag_detector_t *td = make_detector(family, decimate);
    const int W = 1280, H = 720;
    uint8_t *px = malloc((size_t)W * H);
    for (int frame = 0; frame < 12; frame++) {
        poise_pose pose;
        random_pose(&body, &pose, urand(-POISE_PI, POISE_PI));
        poise_fk fk;
        poise_fk_compute(&body, &pose, &fk);
        for (int c = 0; c < 4; c++) {
            poise_camera cam;
            poise_camera_init(&cam, "cam", W, H, 62 * POISE_DEG);
            cam.dist[0] = -0.12 + 0.05 * c, cam.dist[1] = 0.03, cam.dist[2] = 0.0008,
            cam.dist[3] = -0.0005, cam.dist[4] = 0;
            double az = c * POISE_PI / 2 + urand(-0.3, 0.3), dist = urand(1.5, 2.1);
            poise_vec3 target = {0, urand(0.9, 1.2), 0};
            poise_vec3 eye = {dist * sin(az), urand(1.0, 1.6), dist * cos(az)};
            poise_camera_look_at(&cam, eye, target, poise_v3(0, 1, 0));
            double vis[MAX_TAGS];
            poise_render_subframe sf = {&body, &pose, tags, ntags, NULL, 0};
            if (poise_render_frame(r, &cam, &sf, 1, 1000 + frame * 4 + c, px, vis, &err)) {
                CHECK(0, "render: %s", err.message);
                continue;
            }
            image_u8_t im = {.width = W, .height = H, .stride = W, .buf = px};
            zarray_t *dets = apriltag_detector_detect(td, &im);
            int nd = zarray_size(dets);
            for (int i = 0; i < nd; i++) {
                apriltag_detection_t *det;
                zarray_get(dets, i, &det);
                int known = 0;
                for (int k = 0; k < ntags; k++)
                    known |= tags[k].id == det->id;
                st->false_ids += !known;
            }
            for (int k = 0; k < ntags; k++) {
                double truth[4][2];
                if (poise_tag_corners_px(&cam, &tags[k], &fk, truth)) continue;
                /* projected side: the shortest edge of the projected black square */
                double side = INFINITY;
                for (int e = 0; e < 4; e++)
                    side = fmin(side, hypot(truth[(e + 1) % 4][0] - truth[e][0],
                                            truth[(e + 1) % 4][1] - truth[e][1]));
                if (side < 40 || vis[k] < 0.9) continue;
                st->eligible++;
                for (int i = 0; i < nd; i++) {
                    apriltag_detection_t *det;
                    zarray_get(dets, i, &det);
                    if (det->id != tags[k].id) continue;
                    st->found++;
                    for (int e = 0; e < 4; e++) {
                        double dx = det->p[e][0] - truth[e][0], dy = det->p[e][1] - truth[e][1];
                        st->sum_dx += dx, st->sum_dy += dy, st->nconv++;
                        /* AprilTag 3.3 -> OpenCV pixel centres: subtract 0.5 */
                        if (st->nerr < MAX_ERR) st->err[st->nerr++] = hypot(dx - 0.5, dy - 0.5);
                    }
                    break;
                }
                int hit = 0;
                for (int i = 0; i < nd; i++) {
                    apriltag_detection_t *det;
                    zarray_get(dets, i, &det);
                    hit |= det->id == tags[k].id;
                }
                if (!hit)
                    check_note("missed: frame %d camera %d tag id %d, side %.1f px, visible %.3f, "
                               "corner 0 at (%.0f, %.0f)",
                               frame, c, tags[k].id, side, vis[k], truth[0][0], truth[0][1]);
            }
            apriltag_detections_destroy(dets);
        }
    }
    free(px);
    apriltag_detector_destroy(td);
    tag36h11_destroy(family);
    poise_renderer_destroy(r);
}

static void report(const char *what, float decimate, double noise, double max_median) {
    static stats st;
    run(decimate, noise, &st);
    double recall = st.eligible ? (double)st.found / st.eligible : 0;
    qsort(st.err, st.nerr, sizeof st.err[0], cmp_double);
    double median = st.nerr ? st.err[st.nerr / 2] : INFINITY;
    double p90 = st.nerr ? st.err[(int)(0.9 * st.nerr)] : INFINITY;
    double mdx = st.nconv ? st.sum_dx / st.nconv : NAN, mdy = st.nconv ? st.sum_dy / st.nconv : NAN;
    check_note("%s (decimate %.0f, noise sigma %.1f): recall %d/%d = %.1f%% of tags with side >= "
               "40 px and visible >= 0.9; corner error median %.3f px, 90th percentile %.3f px; "
               "false ids %d",
               what, decimate, noise, st.found, st.eligible, 100 * recall, median, p90,
               st.false_ids);
    check_note("%s: detector - truth (raw AprilTag 3.3 corners) mean (%+.3f, %+.3f) px: "
               "OpenCV = AprilTag - 0.5",
               what, mdx, mdy);
    CHECK(st.eligible >= 80, "only %d eligible tags: the scene does not test enough", st.eligible);
    CHECK(recall >= 0.98, "recall %.3f < 0.98", recall);
    CHECK(median <= max_median, "median corner error %.3f px > %.2f", median, max_median);
    CHECK(st.false_ids == 0, "%d detections with ids not in the scene", st.false_ids);
    CHECK_NEAR(mdx, 0.5, 0.1, "detector - truth, x (px)");
    CHECK_NEAR(mdy, 0.5, 0.1, "detector - truth, y (px)");
}

int main(void) {
    report("clean", 1.0f, 0.0, 0.3);
    report("noisy", 2.0f, 3.0, 0.3);
    return check_done();
}
