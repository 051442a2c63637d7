/* Lower-body analytic IK (paper appendix): feet reproduced exactly over random
 * stances, root knee exact, pelvis exact when the request is feasible, the
 * projection fallback (and its continuity with the intersection), the
 * tradeoff options, the unreachable free foot, and a timing figure. */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include <stdlib.h>
#include <time.h>

#include "check.h"
#include "poise/lower_body.h"

static double urand(unsigned *s) {
    *s = *s * 1664525u + 1013904223u;
    return (*s >> 8) / 16777216.0;
}
static double srand1(unsigned *s) {
    return 2.0 * urand(s) - 1.0;
}

/* Position error and orientation error (rad) of the achieved foot frames. */
static void foot_errors(const poise_body *b, const poise_pose *pose, const poise_xform want[2],
                        double pos_err[2], double rot_err[2]) {
    poise_xform got[2];
    poise_lower_body_feet(b, pose, got);
    for (int s = 0; s < 2; s++) {
        pos_err[s] = poise_v3_dist(got[s].pos, want[s].pos);
        rot_err[s] = poise_quat_angle_between(got[s].rot, want[s].rot);
    }
}

/* A random stance: ankles at a random width (narrow 0.05 m .. wide 0.55 m), one
 * foot up to 0.35 m ahead, feet turned +-25 deg and, half the time, tilted a
 * few degrees (uneven ground). Ankle height from the body. */
static void random_stance(const poise_body *b, unsigned *seed, poise_lb_input *in) {
    double width = 0.05 + 0.5 * urand(seed), ahead = 0.35 * srand1(seed);
    double ankle_y = b->offset[POISE_PELVIS].y + b->offset[POISE_HIP_L].y +
                     b->offset[POISE_KNEE_L].y + b->offset[POISE_ANKLE_L].y;
    int tilt = urand(seed) < 0.5;
    for (int s = 0; s < 2; s++) {
        double sx = s == POISE_LEFT ? 1 : -1;
        in->foot[s].pos = poise_v3(sx * 0.5 * width, ankle_y, s == POISE_LEFT ? ahead : 0);
        poise_quat q = poise_quat_about(1, 25 * POISE_DEG * srand1(seed));
        if (tilt) {
            q = poise_quat_mul(q, poise_quat_about(0, 5 * POISE_DEG * srand1(seed)));
            q = poise_quat_mul(q, poise_quat_about(2, 5 * POISE_DEG * srand1(seed)));
        }
        in->foot[s].rot = q;
        in->knee[s] = 90 * POISE_DEG * urand(seed);
    }
    in->root = urand(seed) < 0.5 ? POISE_LEFT : POISE_RIGHT;
    in->ankle_offset_x = 10 * POISE_DEG * srand1(seed);
    in->ankle_offset_z = 10 * POISE_DEG * srand1(seed);
    in->pelvis_x = 20 * POISE_DEG * srand1(seed);
    in->pelvis_y = 20 * POISE_DEG * srand1(seed);
    in->pelvis_z = 20 * POISE_DEG * srand1(seed);
}

static void test_rest(const poise_body *b) {
    poise_pose rest, pose;
    poise_pose_rest(b, &rest);
    poise_lb_input in = {0};
    poise_lower_body_feet(b, &rest, in.foot);
    for (int root = 0; root < 2; root++) {
        in.root = root;
        poise_pose_rest(b, &pose);
        pose.root_pos = poise_v3(1, 2, 3);
        poise_lb_result res;
        poise_lower_body_solve(b, &in, NULL, &pose, &res);
        double worst = poise_v3_dist(pose.root_pos, rest.root_pos);
        for (int i = 0; i < POISE_ANGLE_COUNT; i++)
            worst = fmax(worst, fabs(pose.angle[i]));
        worst = fmax(worst, poise_quat_angle_between(pose.root_rot, rest.root_rot));
        CHECK(worst < 1e-12, "rest feet, straight knees, zero pelvis -> rest pose (root %d): %g",
              root, worst);
        CHECK(res.pelvis_error < 1e-12 && !res.free_knee_changed && res.free_reach_error == 0,
              "rest: nothing given up (pelvis error %g)", res.pelvis_error);
    }
    check_note("rest stance reproduces the rest pose exactly for either root foot");
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void test_random_feet(const poise_body *b) {
    unsigned seed = 12345;
    enum { NS = 4000 };
    static double pel[NS];
    int n = NS, reached = 0, fallbacks = 0, knee_changed = 0, clamped = 0;
    double worst_pos = 0, worst_rot = 0, worst_root_knee = 0, max_pelvis_err = 0;
    for (int i = 0; i < n; i++) {
        poise_lb_input in;
        random_stance(b, &seed, &in);
        poise_pose pose;
        poise_pose_rest(b, &pose);
        poise_lb_result res;
        poise_lower_body_solve(b, &in, NULL, &pose, &res);
        double pe[2], re[2];
        foot_errors(b, &pose, in.foot, pe, re);
        int rk = in.root == POISE_RIGHT ? POISE_DOF_KNEE_R_X : POISE_DOF_KNEE_L_X;
        worst_root_knee = fmax(worst_root_knee, fabs(pose.angle[rk - 6] - in.knee[in.root]));
        /* The root foot never depends on reachability. */
        worst_pos = fmax(worst_pos, pe[in.root]);
        worst_rot = fmax(worst_rot, re[in.root]);
        if (res.free_reach_error == 0 && !res.ankle_clamped) {
            reached++;
            worst_pos = fmax(worst_pos, pe[1 - in.root]);
            worst_rot = fmax(worst_rot, re[1 - in.root]);
        } else {
            CHECK_NEAR(pe[1 - in.root], res.free_reach_error, 1e-9, "reported free-foot miss");
        }
        fallbacks += res.fallback_used;
        knee_changed += res.free_knee_changed;
        clamped += res.ankle_clamped;
        max_pelvis_err = fmax(max_pelvis_err, res.pelvis_error);
        pel[i] = res.pelvis_error;
    }
    qsort(pel, NS, sizeof pel[0], cmp_double);
    CHECK(worst_pos <= 1e-9, "feet positions exact: worst %.3g m", worst_pos);
    CHECK(worst_rot <= 1e-9, "feet orientations exact: worst %.3g rad", worst_rot);
    CHECK(worst_root_knee == 0, "root knee exact: worst %.3g rad", worst_root_knee);
    CHECK(reached > n * 9 / 10, "most random stances reachable: %d of %d", reached, n);
    check_note(
        "%d random stances (knees 0-90 deg, pelvis +-20 deg, ankle offsets +-10 deg, "
        "width 0.05-0.55 m, one foot up to 0.35 m ahead): %d with the free foot reached, "
        "worst foot error %.2g m / %.2g rad, root knee error %.2g; fallback used %d, free "
        "knee changed %d, ankle clamped %d; pelvis error (knees exact, independent random knees) "
        "median %.1f deg, 90%% %.1f deg, max %.1f deg",
        n, reached, worst_pos, worst_rot, worst_root_knee, fallbacks, knee_changed, clamped,
        pel[NS / 2] / POISE_DEG, pel[NS * 9 / 10] / POISE_DEG, max_pelvis_err / POISE_DEG);
}

/* A pose made by forward kinematics from random lower-body angles is a
 * feasible request: reading it back and solving must give the pelvis (and the
 * whole lower body) back exactly. */
static void test_feasible_exact(const poise_body *b) {
    unsigned seed = 777;
    int n = 2000;
    double worst_pelvis = 0, worst_joint = 0;
    for (int i = 0; i < n; i++) {
        poise_pose p;
        poise_pose_rest(b, &p);
        p.root_pos = poise_v3(0.3 * srand1(&seed), 0.9, 0.3 * srand1(&seed));
        p.root_rot = poise_quat_mul(poise_quat_about(1, srand1(&seed)),
                                    poise_quat_about(0, 0.3 * srand1(&seed)));
        for (int s = 0; s < 2; s++) {
            int o = s ? POISE_DOF_HIP_R_X - POISE_DOF_HIP_L_X : 0;
            p.angle[POISE_DOF_HIP_L_X + o - 6] = -0.6 * urand(&seed);
            p.angle[POISE_DOF_HIP_L_Y + o - 6] = 0.3 * srand1(&seed);
            p.angle[POISE_DOF_HIP_L_Z + o - 6] = 0.3 * srand1(&seed);
            p.angle[POISE_DOF_KNEE_L_X + o - 6] = 1.4 * urand(&seed);
            p.angle[POISE_DOF_ANKLE_L_X + o - 6] = 0.4 * srand1(&seed);
            p.angle[POISE_DOF_ANKLE_L_Z + o - 6] = 0.3 * srand1(&seed);
        }
        int root = i & 1;
        poise_lb_input in;
        poise_lower_body_read(b, &p, root, NULL, &in);
        poise_pose q;
        poise_pose_rest(b, &q);
        poise_lb_result res;
        poise_lower_body_solve(b, &in, NULL, &q, &res);
        worst_pelvis = fmax(worst_pelvis, res.pelvis_error);
        poise_fk fa, fb;
        poise_fk_compute(b, &p, &fa);
        poise_fk_compute(b, &q, &fb);
        for (int j = POISE_HIP_L; j < POISE_JOINT_COUNT; j++)
            worst_joint = fmax(worst_joint, poise_v3_dist(fa.joint[j].pos, fb.joint[j].pos));
        worst_joint = fmax(worst_joint, poise_v3_dist(fa.joint[0].pos, fb.joint[0].pos));
        CHECK(!res.free_knee_changed, "feasible request keeps the free knee (pose %d)", i);
    }
    CHECK(worst_pelvis < 1e-9, "feasible requests: pelvis error %.3g rad", worst_pelvis);
    CHECK(worst_joint < 1e-9, "feasible requests: leg joints reproduced, worst %.3g m",
          worst_joint);
    check_note("%d poses read back and re-solved: pelvis error <= %.2g rad, leg joints within "
               "%.2g m",
               n, worst_pelvis, worst_joint);
}

/* The hip ray lies in the circle's plane: pelvis Z chosen so that the hip
 * vector is perpendicular to the root-hip -> free-ankle line. Also: the
 * fallback and the intersection give the same free hip (continuity). */
static void test_fallback(const poise_body *b) {
    poise_pose rest, pose;
    poise_pose_rest(b, &rest);
    poise_lb_input in = {0};
    poise_lower_body_feet(b, &rest, in.foot);
    in.root = POISE_LEFT;
    in.knee[0] = in.knee[1] = 0.3;
    /* Root hip position does not depend on the pelvis: solve once to get it. */
    poise_lb_options opt;
    poise_lower_body_options_default(&opt);
    poise_lb_result res;
    poise_lower_body_solve(b, &in, &opt, &pose, &res);
    CHECK(!res.fallback_used, "normal stance uses the intersection");
    poise_fk fk;
    poise_fk_compute(b, &pose, &fk);
    poise_vec3 n = poise_v3_normalize(poise_v3_sub(in.foot[1].pos, fk.joint[POISE_HIP_L].pos));
    /* Hip vector (toward -X of the pelvis for a left root) rotated by Rz(z):
     * (-cos z, -sin z, 0) . n = 0. */
    in.pelvis_z = atan(-n.x / n.y);
    poise_lower_body_solve(b, &in, &opt, &pose, &res);
    double pe[2], re[2];
    foot_errors(b, &pose, in.foot, pe, re);
    CHECK(res.fallback_used, "hip vector in the plane -> projection fallback");
    CHECK(pe[0] < 1e-9 && pe[1] < 1e-9 && re[0] < 1e-9 && re[1] < 1e-9,
          "fallback keeps the feet: %.3g %.3g m", pe[0], pe[1]);
    check_note("fallback at pelvis z = %.2f deg: pelvis error %.2f deg, feet error %.2g m",
               in.pelvis_z / POISE_DEG, res.pelvis_error / POISE_DEG, fmax(pe[0], pe[1]));

    /* Continuity: for many requests, forcing the fallback (angle 89 deg) gives
     * the same free hip as the intersection. */
    unsigned seed = 99;
    double worst = 0;
    int compared = 0;
    for (int i = 0; i < 1000; i++) {
        random_stance(b, &seed, &in);
        poise_lower_body_options_default(&opt);
        poise_pose a, c;
        poise_pose_rest(b, &a);
        poise_pose_rest(b, &c);
        poise_lb_result ra, rc;
        poise_lower_body_solve(b, &in, &opt, &a, &ra);
        opt.fallback_angle = 89.9 * POISE_DEG;
        poise_lower_body_solve(b, &in, &opt, &c, &rc);
        if (ra.fallback_used || !rc.fallback_used) continue;
        compared++;
        poise_fk fa, fc;
        poise_fk_compute(b, &a, &fa);
        poise_fk_compute(b, &c, &fc);
        int fh = in.root == POISE_LEFT ? POISE_HIP_R : POISE_HIP_L;
        worst = fmax(worst, poise_v3_dist(fa.joint[fh].pos, fc.joint[fh].pos));
    }
    CHECK(compared > 500 && worst < 1e-9,
          "intersection and projection agree on the circle: %d compared, worst %.3g m", compared,
          worst);
    check_note("intersection vs forced projection over %d stances: free hip differs by <= %.2g m",
               compared, worst);
}

static void test_tradeoffs(const poise_body *b) {
    unsigned seed = 4242;
    int n = 500, exact = 0;
    double worst_feet = 0, worst_pel = 0;
    int blend_ordered = 0, blend_n = 0;
    for (int i = 0; i < n; i++) {
        poise_lb_input in;
        random_stance(b, &seed, &in);
        poise_lb_options opt;
        poise_lower_body_options_default(&opt);
        poise_pose p0, p1, p2;
        poise_pose_rest(b, &p0);
        p1 = p0, p2 = p0;
        poise_lb_result r0, r1, r2;
        poise_lower_body_solve(b, &in, &opt, &p0, &r0);
        opt.tradeoff = POISE_LB_PELVIS_EXACT;
        poise_lower_body_solve(b, &in, &opt, &p1, &r1);
        opt.tradeoff = POISE_LB_BLEND;
        opt.knee_weight = 0.5;
        poise_lower_body_solve(b, &in, &opt, &p2, &r2);
        if (r1.free_reach_error == 0 && !r1.ankle_clamped && !r1.free_knee_changed) continue;
        if (r1.free_reach_error == 0 && !r1.ankle_clamped && r1.pelvis_error < 1e-9) {
            /* Pelvis exact reached: the free knee gave. */
            exact++;
            double pe[2], re[2];
            foot_errors(b, &p1, in.foot, pe, re);
            worst_feet = fmax(worst_feet, fmax(pe[0], pe[1]));
            worst_pel = fmax(worst_pel, r1.pelvis_error);
            if (r0.free_reach_error == 0 && r2.free_reach_error == 0 && !r0.ankle_clamped &&
                !r2.ankle_clamped) {
                blend_n++;
                blend_ordered += r2.pelvis_error <= r0.pelvis_error + 1e-12;
            }
        }
    }
    CHECK(exact > n / 2, "PELVIS_EXACT reaches the pelvis in most stances: %d of %d", exact, n);
    CHECK(worst_feet < 1e-9, "PELVIS_EXACT keeps the feet: %.3g m", worst_feet);
    CHECK(blend_ordered == blend_n, "BLEND 0.5 pelvis error <= KNEES_EXACT's: %d of %d",
          blend_ordered, blend_n);
    check_note("PELVIS_EXACT: pelvis exact (<= %.2g rad) with feet exact in %d of %d stances; "
               "BLEND 0.5 between the two in %d of %d",
               worst_pel, exact, n, blend_ordered, blend_n);
}

static void test_unreachable(const poise_body *b) {
    poise_pose rest, pose;
    poise_pose_rest(b, &rest);
    poise_lb_input in = {0};
    poise_lower_body_feet(b, &rest, in.foot);
    in.root = POISE_RIGHT;
    in.foot[POISE_LEFT].pos.x += 1.2; /* a 1.4 m stride sideways */
    in.knee[POISE_LEFT] = 0.5;
    poise_lb_result res;
    poise_lower_body_solve(b, &in, NULL, &pose, &res);
    double pe[2], re[2];
    foot_errors(b, &pose, in.foot, pe, re);
    poise_fk fk;
    poise_fk_compute(b, &pose, &fk);
    double d = poise_v3_dist(fk.joint[POISE_HIP_R].pos, in.foot[POISE_LEFT].pos);
    double B = poise_v3_dist(b->offset[POISE_HIP_L], b->offset[POISE_HIP_R]);
    double want = d - B - poise_leg_length(b, POISE_LEFT, 0);
    CHECK(res.free_reach_error > 0.1, "far free foot reported unreachable: %g m",
          res.free_reach_error);
    CHECK_NEAR(res.free_reach_error, want, 1e-12, "miss = |root hip - free ankle| - B - leg");
    CHECK_NEAR(pe[POISE_LEFT], want, 1e-9, "achieved free ankle misses by that much");
    CHECK(pe[POISE_RIGHT] < 1e-9 && re[POISE_LEFT] < 1e-9, "root foot and free foot orientation "
                                                           "kept");
    CHECK(res.free_knee_changed && fabs(res.free_knee) < 1e-9, "free knee straightened");
    check_note("1.4 m wide stance: free ankle missed by %.4f m (expected %.4f), free knee straight",
               res.free_reach_error, want);

    /* Reachable only with a straighter free knee: the knee gives, feet exact. */
    poise_lower_body_feet(b, &rest, in.foot);
    in.foot[POISE_LEFT].pos.x += 0.25;
    in.knee[POISE_LEFT] = 1.2;
    poise_lower_body_solve(b, &in, NULL, &pose, &res);
    foot_errors(b, &pose, in.foot, pe, re);
    CHECK(res.free_knee_changed && res.free_knee < 1.2 && res.free_reach_error == 0,
          "free knee straightened to reach: %g rad", res.free_knee);
    CHECK(pe[0] < 1e-9 && pe[1] < 1e-9, "feet exact after the knee gave");
    check_note("free knee 1.2 rad requested, %.3f rad used to reach a 0.43 m stance",
               res.free_knee);
}

static void bench(const poise_body *b) {
    unsigned seed = 5;
    enum { N = 256 };
    static poise_lb_input ins[N];
    for (int i = 0; i < N; i++)
        random_stance(b, &seed, &ins[i]);
    poise_pose pose;
    poise_pose_rest(b, &pose);
    int reps = 200;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    double sink = 0;
    for (int r = 0; r < reps; r++)
        for (int i = 0; i < N; i++) {
            poise_lb_result res;
            poise_lower_body_solve(b, &ins[i], NULL, &pose, &res);
            sink += pose.angle[POISE_DOF_HIP_L_X - 6];
        }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double ns = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / (reps * N);
    check_note("poise_lower_body_solve: %.0f ns per call (with result; checksum %.3g)", ns, sink);
}

int main(void) {
    poise_body b;
    poise_body_init(&b, 1.75, NULL);
    test_rest(&b);
    test_random_feet(&b);
    test_feasible_exact(&b);
    test_fallback(&b);
    test_tradeoffs(&b);
    test_unreachable(&b);
    bench(&b);
    return check_done();
}
