/* Proves Ceres links and solves through our C bridge (fit/poise/fit_ceres.h): a
 * rigid alignment of 24 points moved by a known transform (62 degrees about an
 * oblique axis, 2.9 m translation), started from identity, must recover the
 * transform to 1e-9 (rotation angle in radians, translation in metres). A second
 * solve corrupts one point by 0.5 m and gives it weight 0: the weights must reach
 * the solver (the same transform comes back). Fewer than 3 points must fail with a
 * message. */
#include <string.h>

#include "check.h"
#include "poise/fit_ceres.h"

#define NPTS 24

/* Deterministic points in a 2 m box (a small LCG; no global state). */
static void make_points(poise_vec3 *p, int n) {
    unsigned s = 12345u;
    for (int i = 0; i < n; i++) {
        double c[3];
        for (int k = 0; k < 3; k++) {
            s = s * 1664525u + 1013904223u;
            c[k] = 2.0 * ((s >> 8) / 16777216.0) - 1.0;
        }
        p[i] = poise_v3(c[0], c[1], c[2]);
    }
}

static void check_recovered(const char *what, poise_xform got, poise_xform want) {
    double ang = poise_quat_angle_between(got.rot, want.rot);
    double dt = poise_v3_dist(got.pos, want.pos);
    check_note("%s: rotation error %.3g rad, translation error %.3g m", what, ang, dt);
    CHECK_NEAR(ang, 0.0, 1e-9, "rotation error (rad)");
    CHECK_NEAR(dt, 0.0, 1e-9, "translation error (m)");
}

int main(void) {
    check_note("Ceres %s", poise_ceres_version());
    poise_vec3 src[NPTS], dst[NPTS];
    make_points(src, NPTS);
    poise_xform truth;
    truth.rot = poise_quat_axis_angle(poise_v3_normalize(poise_v3(1, 2, -3)), 62.0 * POISE_DEG);
    truth.pos = poise_v3(0.3, -1.2, 2.6);
    for (int i = 0; i < NPTS; i++)
        dst[i] = poise_xform_apply(truth, src[i]);

    poise_error err;
    poise_ceres_summary sum;
    poise_xform T = poise_xform_identity();
    int rc = poise_ceres_rigid_align(src, dst, NULL, NPTS, &T, &sum, &err);
    CHECK(rc == 0, "rigid align failed: %s", err.message);
    check_note("unweighted: %d iterations, cost %.3g -> %.3g, %.2f ms, converged %d",
               sum.iterations, sum.initial_cost, sum.final_cost, sum.time_s * 1e3, sum.converged);
    CHECK(sum.converged, "Ceres did not report convergence");
    CHECK(sum.initial_cost > 1.0, "initial cost %.3g: the start was not far from the answer",
          sum.initial_cost);
    check_recovered("unweighted", T, truth);

    /* One corrupted point with weight 0. */
    double w[NPTS];
    for (int i = 0; i < NPTS; i++)
        w[i] = 1.0 + 0.1 * i;
    w[5] = 0.0;
    dst[5] = poise_v3_add(dst[5], poise_v3(0.5, 0, 0));
    T = poise_xform_identity();
    rc = poise_ceres_rigid_align(src, dst, w, NPTS, &T, &sum, &err);
    CHECK(rc == 0, "weighted rigid align failed: %s", err.message);
    check_recovered("weighted, outlier at weight 0", T, truth);

    /* Without the zero weight the outlier must pull the answer away: the weights
     * above really did something. */
    T = poise_xform_identity();
    rc = poise_ceres_rigid_align(src, dst, NULL, NPTS, &T, NULL, &err);
    CHECK(rc == 0, "rigid align with outlier failed: %s", err.message);
    double pulled = poise_v3_dist(T.pos, truth.pos);
    check_note("outlier at weight 1 moves the translation by %.3g m", pulled);
    CHECK(pulled > 1e-3, "an unweighted 0.5 m outlier moved the answer only %.3g m", pulled);

    poise_error_clear(&err);
    rc = poise_ceres_rigid_align(src, dst, NULL, 2, &T, NULL, &err);
    CHECK(rc != 0, "2 points accepted");
    CHECK(strlen(err.message) > 0, "no error message for 2 points");
    check_note("2 points: %s", err.message);
    return check_done();
}
