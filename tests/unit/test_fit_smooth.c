/* The clip smoother (poise_ceres_smooth_corners, fit/poise/fit_ceres.h), on 60
 * frames of a known motion at 30 frames/s: every angle and the root swing
 * sinusoidally (40-frame period; the root turns 90 degrees about the vertical
 * over the clip), tag corners at every joint seen by two distorting cameras
 * with 0.3 px of Gaussian noise, and no corner at all in frames 25-34 (a
 * 10-frame gap). Started from per-frame corner fits (the gap interpolated
 * linearly between frames 24 and 35), it must:
 * 1. bridge the gap by the motion on both sides (minimum jerk): the gap's
 *    mean joint error at most 1/10 of the linear interpolation's [2.9 vs
 *    95.4 mm; 25.1 mm with the second difference alone, gap_jerk 0];
 * 2. not lose the observed frames: their mean joint error no worse than the
 *    per-frame fits' plus 10 %;
 * 3. hold the first nconst frames and every held DOF exactly as given;
 * 4. keep every angle within its limits, with the truth's left knee driven
 *    past its limit (160 degrees) in frames 40-50. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "poise/camera.h"
#include "poise/fit_ceres.h"

enum { NF = 60, GAP0 = 25, GAP1 = 35, NCAM = 2, MAXC = NF * POISE_JOINT_COUNT * 4 * NCAM };

static void truth_pose(const poise_body *b, int f, poise_pose *p) {
    poise_pose_rest(b, p);
    double t = 2 * POISE_PI * f / 40.0;
    p->root_pos = poise_v3(0.3 * sin(t), 0.95 + 0.03 * sin(2 * t), 0.01 * f);
    p->root_rot = poise_quat_about(1, 0.5 * POISE_PI * f / (NF - 1));
    for (int i = 0; i < POISE_ANGLE_COUNT; i++) {
        double lo, hi;
        poise_dof_limits(6 + i, &lo, &hi);
        double mid = 0.5 * (lo + hi), amp = 0.2 * (hi - lo);
        if (amp > 0.4) amp = 0.4;
        p->angle[i] = mid + amp * sin(t + 0.7 * i);
    }
    if (f >= 40 && f <= 50) p->angle[POISE_DOF_KNEE_L_X - 6] = 170 * POISE_DEG;
}

static double joint_error(const poise_body *b, const poise_pose *a, const poise_pose *c) {
    poise_fk fa, fc;
    poise_fk_compute(b, a, &fa);
    poise_fk_compute(b, c, &fc);
    double s = 0;
    for (int j = 0; j < POISE_JOINT_COUNT; j++)
        s += poise_v3_dist(fa.joint[j].pos, fc.joint[j].pos);
    return s / POISE_JOINT_COUNT;
}

static unsigned long long rng = 88172645463325252ull;
static double gauss(void) {
    double u[2];
    for (int k = 0; k < 2; k++) {
        rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17;
        u[k] = ((rng >> 11) + 0.5) / 9007199254740992.0;
    }
    return sqrt(-2 * log(u[0])) * cos(2 * POISE_PI * u[1]);
}

static poise_ceres_corner corners[MAXC];
static int frame_of[MAXC];

int main(void) {
    poise_body b;
    poise_error err;
    poise_body_init(&b, 1.74, &err);
    poise_camera cams[NCAM];
    poise_camera_init(&cams[0], "a", 1280, 720, 60 * POISE_DEG);
    poise_camera_look_at(&cams[0], poise_v3(1.0, 1.5, 3.6), poise_v3(0, 0.9, 0.3),
                         poise_v3(0, 1, 0));
    cams[0].dist[0] = -0.08, cams[0].dist[1] = 0.02;
    cams[1] = cams[0];
    poise_camera_look_at(&cams[1], poise_v3(-3.2, 1.2, -1.5), poise_v3(0, 0.9, 0.3),
                         poise_v3(0, 1, 0));
    poise_pose truth[NF], start[NF], out[NF];
    int n = 0;
    for (int f = 0; f < NF; f++) {
        truth_pose(&b, f, &truth[f]);
        if (f >= GAP0 && f < GAP1) continue;
        poise_fk fk;
        poise_fk_compute(&b, &truth[f], &fk);
        for (int k = 0; k < NCAM; k++)
            for (int j = 0; j < POISE_JOINT_COUNT; j++)
                for (int q = 0; q < 4; q++) {
                    poise_ceres_corner *c = &corners[n];
                    c->camera = k, c->joint = j;
                    c->local = poise_v3(q % 2 ? 0.03 : -0.03, q / 2 ? 0.03 : -0.03, 0.05);
                    poise_camera_project(&cams[k], poise_xform_apply(fk.joint[j], c->local), c->px,
                                         NULL);
                    c->px[0] += 0.3 * gauss(), c->px[1] += 0.3 * gauss();
                    frame_of[n++] = f;
                }
    }
    /* Per-frame fits, each from the truth (no smoothness): the frame-by-frame
     * tracking's result without its warm-start history. */
    poise_ceres_options o;
    poise_ceres_options_default(&o);
    o.max_iterations = 50;
    int per_frame_ok = 1;
    for (int f = 0, at = 0; f < NF; f++) {
        start[f] = truth[f];
        int m = 0;
        while (at + m < n && frame_of[at + m] == f)
            m++;
        if (m) {
            signed char held[POISE_DOF_COUNT] = {0};
            if (poise_ceres_fit_corners(&b, cams, corners + at, m, 2.0, NULL, NULL, 0, &o,
                                        &start[f], held, NULL, &err))
                per_frame_ok = 0;
        }
        at += m;
    }
    CHECK(per_frame_ok, "per-frame corner fit failed: %s", err.message);
    for (int f = GAP0; f < GAP1; f++) {
        double u = (double)(f - (GAP0 - 1)) / (GAP1 - (GAP0 - 1));
        poise_pose *p = &start[f], *a = &start[GAP0 - 1], *c = &start[GAP1];
        p->root_pos = poise_v3_lerp(a->root_pos, c->root_pos, u);
        p->root_rot = poise_quat_slerp(a->root_rot, c->root_rot, u);
        for (int i = 0; i < POISE_ANGLE_COUNT; i++)
            p->angle[i] = (1 - u) * a->angle[i] + u * c->angle[i];
    }
    /* Frames 0-1 as the previous run's end (nconst = 2); the right elbow's
     * angles held in frames 55-59. */
    static unsigned char hold[NF * POISE_DOF_COUNT];
    for (int f = 55; f < NF; f++)
        for (int axis = 0; axis < 3; axis++) {
            int d = poise_joint_dof(POISE_ELBOW_R, axis);
            if (d >= 6) hold[f * POISE_DOF_COUNT + d] = 1;
        }
    memcpy(out, start, sizeof out);
    poise_ceres_summary sum;
    int rc = poise_ceres_smooth_corners(&b, cams, corners, frame_of, n, NF, 2, hold, 2.0, 5.0, 50.0,
                                        2, &o, out, &sum, &err);
    CHECK(rc == 0, "smoother failed: %s", err.message);
    check_note("smoother: %d iterations, cost %.1f -> %.1f, %.2f s", sum.iterations,
               sum.initial_cost, sum.final_cost, sum.time_s);

    double gap_lin = 0, gap_smooth = 0, obs_start = 0, obs_smooth = 0;
    int nobs = 0;
    for (int f = 2; f < NF; f++) {
        double es = joint_error(&b, &start[f], &truth[f]), eo = joint_error(&b, &out[f], &truth[f]);
        if (f >= GAP0 && f < GAP1) {
            gap_lin += es / (GAP1 - GAP0), gap_smooth += eo / (GAP1 - GAP0);
        } else {
            obs_start += es, obs_smooth += eo, nobs++;
        }
    }
    obs_start /= nobs, obs_smooth /= nobs;
    check_note("10-frame gap: mean joint error %.2f mm linear, %.2f mm smoothed", 1e3 * gap_lin,
               1e3 * gap_smooth);
    CHECK(gap_smooth <= 0.1 * gap_lin,
          "the gap is bridged no better than linearly (%.2f vs %.2f mm)", 1e3 * gap_smooth,
          1e3 * gap_lin);
    check_note("observed frames: mean joint error %.3f mm per frame, %.3f mm smoothed",
               1e3 * obs_start, 1e3 * obs_smooth);
    CHECK(obs_smooth <= 1.1 * obs_start, "smoothing lost the observed frames (%.3f vs %.3f mm)",
          1e3 * obs_smooth, 1e3 * obs_start);

    int const_exact =
        !memcmp(&out[0], &start[0], sizeof out[0]) && !memcmp(&out[1], &start[1], sizeof out[1]);
    CHECK(const_exact, "the nconst frames moved");
    int held_exact = 1;
    for (int f = 55; f < NF; f++)
        for (int d = 6; d < POISE_DOF_COUNT; d++)
            if (hold[f * POISE_DOF_COUNT + d] && out[f].angle[d - 6] != start[f].angle[d - 6])
                held_exact = 0;
    CHECK(held_exact, "a held DOF moved");
    double worst = 0;
    for (int f = 0; f < NF; f++)
        for (int d = 6; d < POISE_DOF_COUNT; d++) {
            double lo, hi;
            poise_dof_limits(d, &lo, &hi);
            double v = out[f].angle[d - 6], past = v < lo ? lo - v : v > hi ? v - hi : 0;
            if (past > worst) worst = past;
        }
    double knee = out[45].angle[POISE_DOF_KNEE_L_X - 6] / POISE_DEG;
    check_note("left knee at frame 45: %.4f deg (truth 170, limit 160); worst excess %.2e rad",
               knee, worst);
    CHECK(worst == 0, "an angle left its limits by %.3e rad", worst);
    CHECK_NEAR(knee, 160.0, 0.5, "knee held at its limit (deg)");

    /* Bad input: a corner naming a frame outside the run. */
    frame_of[0] = NF;
    CHECK(poise_ceres_smooth_corners(&b, cams, corners, frame_of, n, NF, 0, NULL, 2.0, 5.0, 50.0, 2,
                                     &o, out, NULL, &err) != 0,
          "a corner of frame %d (of %d) was accepted", NF, NF);
    check_note("bad frame index: %s", err.message);
    frame_of[0] = 0;
    CHECK(poise_ceres_smooth_corners(&b, cams, corners, frame_of, n, NF, 0, NULL, 2.0, 5.0, -1.0, 2,
                                     &o, out, NULL, &err) != 0,
          "a negative gap weight was accepted");
    check_note("negative gap weight: %s", err.message);
    return check_done();
}
