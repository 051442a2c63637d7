/* The fit bridge (fit/poise/fit_ceres.h):
 * 1. marker fit: markers at every joint and end site of a known pose (non-zero
 *    root rotation, all angles inside the limits), started from a perturbed
 *    pose 0.3 rad away: the joint positions come back to 1e-6 m;
 * 2. limits: targets made by a pose with the left knee bent past its limit
 *    (170 deg > 160): the fitted knee is exactly at the limit, never beyond;
 * 3. corner fit: tag corners of a known pose projected through a distorting
 *    camera; the pose is recovered to 1e-5 m in joint positions from a
 *    perturbed start, with one camera and with two;
 * 4. silence: stdout and stderr, redirected to files around every solve
 *    (including one that fails: no markers), stay empty (Ceres and glog quiet). */
#define _POSIX_C_SOURCE 200809L
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "poise/camera.h"
#include "poise/fit_ceres.h"

static void test_pose(const poise_body *b, poise_pose *p) {
    poise_pose_rest(b, p);
    p->root_pos = poise_v3(0.2, 0.95, -0.3);
    p->root_rot = poise_quat_axis_angle(poise_v3_normalize(poise_v3(0.2, 1, 0.1)), 2.5);
    for (int i = 0; i < POISE_ANGLE_COUNT; i++) {
        double lo, hi;
        poise_dof_limits(6 + i, &lo, &hi);
        p->angle[i] = lo + (hi - lo) * (0.3 + 0.4 * ((i * 37) % 11) / 10.0);
    }
}

static int markers_of(const poise_body *b, const poise_pose *p, poise_ceres_marker *m,
                      poise_vec3 *y) {
    poise_fk fk;
    poise_fk_compute(b, p, &fk);
    int n = 0;
    for (int j = 0; j < POISE_JOINT_COUNT; j++) {
        m[n].joint = j ? poise_joint_parent(j) : 0;
        m[n].local = j ? b->offset[j] : poise_v3(0, 0, 0);
        y[n++] = fk.joint[j].pos;
    }
    for (int e = 0; e < POISE_END_COUNT; e++) {
        m[n].joint = poise_end_site_parent(e);
        m[n].local = b->end_offset[e];
        y[n++] = fk.end[e];
    }
    return n;
}

static double max_joint_error(const poise_body *b, const poise_pose *a, const poise_pose *c) {
    poise_fk fa, fc;
    poise_fk_compute(b, a, &fa);
    poise_fk_compute(b, c, &fc);
    double mx = 0;
    for (int j = 0; j < POISE_JOINT_COUNT; j++) {
        double d = poise_v3_dist(fa.joint[j].pos, fc.joint[j].pos);
        if (d > mx) mx = d;
    }
    return mx;
}

static void perturb(poise_pose *p, double by) {
    p->root_pos = poise_v3_add(p->root_pos, poise_v3(0.05, -0.03, 0.04));
    p->root_rot = poise_quat_mul(poise_quat_about(1, by), p->root_rot);
    for (int i = 0; i < POISE_ANGLE_COUNT; i++)
        p->angle[i] += (i % 2 ? by : -by) * 0.5;
}

int main(void) {
    /* Redirect stdout/stderr to files for the whole solve section. */
    const char *tmp = check_env("POISE_TMP");
    char out_path[512], err_path[512];
    snprintf(out_path, sizeof out_path, "%s/fit_ceres_stdout.txt", tmp);
    snprintf(err_path, sizeof err_path, "%s/fit_ceres_stderr.txt", tmp);
    fflush(stdout), fflush(stderr);
    int saved_out = dup(1), saved_err = dup(2);
    int fo = open(out_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    int fe = open(err_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fo, 1), dup2(fe, 2);

    poise_body b;
    poise_error err;
    poise_body_init(&b, 1.74, &err);
    poise_pose truth, pose;
    test_pose(&b, &truth);
    poise_ceres_marker m[POISE_JOINT_COUNT + POISE_END_COUNT];
    poise_vec3 y[POISE_JOINT_COUNT + POISE_END_COUNT];
    int n = markers_of(&b, &truth, m, y);
    pose = truth;
    perturb(&pose, 0.3);
    poise_ceres_options o;
    poise_ceres_options_default(&o);
    o.max_iterations = 100;
    o.cold_start = 1;
    o.damping = 0;
    poise_ceres_summary sum;
    int rc1 = poise_ceres_fit_markers(&b, m, NULL, n, y, NULL, &o, &pose, NULL, &sum, &err);
    double e1 = max_joint_error(&b, &pose, &truth);
    int it1 = sum.iterations;

    /* Limits: the knee bent past 160 degrees. */
    poise_pose bent = truth;
    bent.angle[POISE_DOF_KNEE_L_X - 6] = 170 * POISE_DEG;
    n = markers_of(&b, &bent, m, y);
    pose = truth;
    signed char held[POISE_DOF_COUNT] = {0};
    int rc2 = poise_ceres_fit_markers(&b, m, NULL, n, y, NULL, &o, &pose, held, &sum, &err);
    double knee = pose.angle[POISE_DOF_KNEE_L_X - 6];
    int held_knee = held[POISE_DOF_KNEE_L_X];

    /* Corners: 4 per "tag" at every joint, a square 6 cm wide in its frame. */
    poise_camera cams[2];
    poise_camera_init(&cams[0], "a", 1280, 720, 60 * POISE_DEG);
    poise_camera_look_at(&cams[0], poise_v3(1.0, 1.5, 3.2), poise_v3(0.2, 0.9, -0.3),
                         poise_v3(0, 1, 0));
    cams[0].dist[0] = -0.08, cams[0].dist[1] = 0.02, cams[0].dist[2] = 0.001;
    cams[1] = cams[0];
    poise_camera_look_at(&cams[1], poise_v3(-2.8, 1.2, -1.5), poise_v3(0.2, 0.9, -0.3),
                         poise_v3(0, 1, 0));
    double e3[2] = {1, 1};
    int rc3[2] = {-1, -1};
    for (int ncam = 1; ncam <= 2; ncam++) {
        poise_ceres_corner c[POISE_JOINT_COUNT * 4 * 2];
        poise_fk fk;
        poise_fk_compute(&b, &truth, &fk);
        int nc = 0;
        for (int k = 0; k < ncam; k++)
            for (int j = 0; j < POISE_JOINT_COUNT; j++)
                for (int q = 0; q < 4; q++) {
                    c[nc].camera = k;
                    c[nc].joint = j;
                    c[nc].local = poise_v3(q % 2 ? 0.03 : -0.03, q / 2 ? 0.03 : -0.03, 0.05);
                    poise_camera_project(&cams[k], poise_xform_apply(fk.joint[j], c[nc].local),
                                         c[nc].px, NULL);
                    nc++;
                }
        pose = truth;
        perturb(&pose, 0.1);
        rc3[ncam - 1] = poise_ceres_fit_corners(&b, cams, c, nc, 2.0, NULL, NULL, 0, &o, &pose,
                                                NULL, &sum, &err);
        e3[ncam - 1] = max_joint_error(&b, &pose, &truth);
    }
    poise_error ferr;
    int rc4 = poise_ceres_fit_markers(&b, m, NULL, 0, y, NULL, &o, &pose, NULL, NULL, &ferr);

    fflush(stdout), fflush(stderr);
    dup2(saved_out, 1), dup2(saved_err, 2);
    close(fo), close(fe);

    CHECK(rc1 == 0, "marker fit failed: %s", err.message);
    check_note("marker fit from 0.3 rad off: max joint error %.2e m in %d iterations", e1, it1);
    CHECK_NEAR(e1, 0, 1e-6, "marker fit joint error (m)");
    CHECK(rc2 == 0, "limit fit failed");
    check_note("knee target 170 deg: fitted %.6f deg (limit 160), held %d", knee / POISE_DEG,
               held_knee);
    CHECK_NEAR(knee / POISE_DEG, 160.0, 1e-9, "knee at its limit (deg)");
    CHECK(held_knee == 1, "the knee is not in the active set (%d)", held_knee);
    for (int k = 0; k < 2; k++) {
        CHECK(rc3[k] == 0, "corner fit with %d camera(s) failed", k + 1);
        check_note("corner fit, %d camera(s): max joint error %.2e m", k + 1, e3[k]);
        CHECK_NEAR(e3[k], 0, 1e-5, "corner fit joint error (m)");
    }
    CHECK(rc4 != 0, "a fit without markers succeeded");
    check_note("no markers: %s", ferr.message);
    FILE *f = fopen(out_path, "rb");
    FILE *g = fopen(err_path, "rb");
    long so = -1, se = -1;
    if (f) fseek(f, 0, SEEK_END), so = ftell(f), fclose(f);
    if (g) fseek(g, 0, SEEK_END), se = ftell(g), fclose(g);
    check_note("bytes written by the solves: stdout %ld, stderr %ld", so, se);
    CHECK(so == 0 && se == 0, "Ceres or glog printed (stdout %ld bytes, stderr %ld bytes)", so, se);
    return check_done();
}
