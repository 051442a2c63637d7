/* Arms: random reachable wrist targets reached (by full-body FK) within 1e-9 m
 * for random torsos and swivels; the swivel moves the elbow on its circle but
 * not the wrist, outward for positive values on both sides; unreachable
 * targets (too far, too near) flagged with the right closest distance; the
 * free arm from parameters; limits; a timing figure. */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include <stdlib.h>
#include <time.h>

#include "check.h"
#include "poise/arms.h"

static double urand(unsigned *s) {
    *s = *s * 1664525u + 1013904223u;
    return (*s >> 8) / 16777216.0;
}
static double srand1(unsigned *s) {
    return 2.0 * urand(s) - 1.0;
}

static int shoulder_of(int side) {
    return side ? POISE_SHOULDER_R : POISE_SHOULDER_L;
}

static void random_torso(const poise_body *b, poise_pose *p, unsigned *seed) {
    poise_pose_rest(b, p);
    p->root_rot = poise_quat_about(1, srand1(seed));
    p->root_pos = poise_v3(srand1(seed), 0.95, srand1(seed));
    int dofs[] = {POISE_DOF_ABDOMEN_X,  POISE_DOF_ABDOMEN_Y,  POISE_DOF_ABDOMEN_Z,
                  POISE_DOF_CHEST_X,    POISE_DOF_CHEST_Y,    POISE_DOF_CHEST_Z,
                  POISE_DOF_COLLAR_L_Y, POISE_DOF_COLLAR_L_Z, POISE_DOF_COLLAR_R_Y,
                  POISE_DOF_COLLAR_R_Z};
    for (unsigned i = 0; i < sizeof dofs / sizeof dofs[0]; i++)
        p->angle[dofs[i] - 6] = 0.3 * srand1(seed);
}

static void test_reach(const poise_body *b) {
    unsigned seed = 31;
    int n = 5000, inside = 0, front = 0, front_inside = 0;
    double worst = 0, worst_elbow = 0;
    for (int i = 0; i < n; i++) {
        poise_pose p;
        random_torso(b, &p, &seed);
        int side = i & 1, sh = shoulder_of(side);
        poise_fk fk;
        poise_fk_compute(b, &p, &fk);
        const poise_xform *collar = &fk.joint[sh - 1];
        double maxr, minr;
        poise_vec3 S;
        poise_arm_reach(b, side, collar, poise_v3(0, 0, 0), &S, &maxr, &minr);
        /* A random direction, a random distance inside the reachable shell. */
        poise_vec3 dir = poise_v3_normalize(poise_v3(srand1(&seed), srand1(&seed), srand1(&seed)));
        double dist = minr + (maxr - minr) * (0.001 + 0.998 * urand(&seed));
        poise_vec3 T = poise_v3_madd(S, dir, dist);
        poise_arm_result r;
        poise_arm_solve_target(b, side, collar, T, 1.2 * srand1(&seed), &p, &r);
        poise_fk_compute(b, &p, &fk);
        double e = poise_v3_dist(fk.joint[sh + 2].pos, T);
        worst = fmax(worst, e);
        CHECK(r.reachable && r.distance < 1e-9, "reachable target flagged reachable (%d)", i);
        CHECK(poise_v3_dist(r.wrist, fk.joint[sh + 2].pos) < 1e-12, "result wrist = FK wrist");
        /* Elbow angle by the law of cosines. */
        double a = poise_body_length(b, side ? POISE_BONE_UPPER_ARM_R : POISE_BONE_UPPER_ARM_L);
        double c = poise_body_length(b, side ? POISE_BONE_FOREARM_R : POISE_BONE_FOREARM_L);
        double flex = acos((dist * dist - a * a - c * c) / (2 * a * c));
        worst_elbow = fmax(worst_elbow, fabs(p.angle[poise_joint_dof(sh + 1, 0) - 6] + flex));
        inside += r.limit_violation == 0;
        /* Targets in front of the chest, on the arm's own side or ahead. */
        poise_vec3 fwd = poise_quat_rotate(collar->rot, poise_v3(0, 0, 1));
        poise_vec3 lat = poise_quat_rotate(collar->rot, poise_v3(side ? -1 : 1, 0, 0));
        if (poise_v3_dot(dir, fwd) > 0.3 && poise_v3_dot(dir, lat) > -0.2) {
            front++;
            front_inside += r.limit_violation == 0;
        }
    }
    CHECK(worst <= 1e-9, "wrist on random reachable targets: worst %.3g m", worst);
    CHECK(worst_elbow < 1e-9, "elbow = law of cosines: worst %.3g rad", worst_elbow);
    check_note("%d random reachable targets (random torso, swivel +-1.2 rad): worst wrist error "
               "%.2g m, elbow angle error %.2g rad; shoulder inside its limits in %d (targets "
               "in front on the arm's side: %d of %d)",
               n, worst, worst_elbow, inside, front_inside, front);
}

static void test_swivel(const poise_body *b) {
    poise_pose p;
    poise_pose_rest(b, &p);
    poise_fk fk;
    poise_fk_compute(b, &p, &fk);
    for (int side = 0; side < 2; side++) {
        int sh = shoulder_of(side);
        const poise_xform collar = fk.joint[sh - 1];
        poise_vec3 S;
        poise_arm_reach(b, side, &collar, poise_v3(0, 0, 0), &S, NULL, NULL);
        poise_vec3 T = poise_v3_add(S, poise_v3(0, -0.1, 0.4)); /* forward, slightly down */
        poise_arm_result r0, r1;
        poise_arm_solve_target(b, side, &collar, T, 0.0, &p, &r0);
        double worst_wrist = 0, worst_circle = 0;
        double a = poise_v3_dist(r0.elbow, S);
        poise_vec3 ax = poise_v3_normalize(poise_v3_sub(T, S));
        double along0 = poise_v3_dot(poise_v3_sub(r0.elbow, S), ax);
        double radius = sqrt(a * a - along0 * along0);
        for (int k = -10; k <= 10; k++) {
            double sw = 0.15 * k;
            poise_arm_solve_target(b, side, &collar, T, sw, &p, &r1);
            worst_wrist = fmax(worst_wrist, poise_v3_dist(r1.wrist, T));
            /* The elbow stays on its circle about the axis and has moved by the
             * chord of the swivel angle. */
            double chord = poise_v3_dist(r1.elbow, r0.elbow);
            worst_circle = fmax(worst_circle, fabs(chord - 2 * radius * sin(0.5 * fabs(sw))));
            if (k == 4) {
                double out = side ? r0.elbow.x - r1.elbow.x : r1.elbow.x - r0.elbow.x;
                CHECK(out > 0.02, "positive swivel moves the %s elbow outward: %.3f m",
                      side ? "right" : "left", out);
            }
        }
        CHECK(worst_wrist < 1e-9, "swivel keeps the wrist: %.3g m", worst_wrist);
        CHECK(worst_circle < 1e-9, "elbow moves on its circle by the swivel chord: %.3g",
              worst_circle);
        /* Zero swivel, forward reach: the elbow hangs below the shoulder-target
         * line, in the vertical plane through it. */
        poise_vec3 mid = poise_v3_madd(S, ax, along0);
        poise_vec3 off = poise_v3_sub(r0.elbow, mid);
        CHECK(off.y < -0.9 * radius && fabs(off.x) < 1e-9,
              "swivel 0: elbow straight down of the "
              "axis (%.3f, %.3f)",
              off.x, off.y);
        check_note("%s arm: swivel -1.5..1.5 rad keeps the wrist within %.2g m, elbow on its "
                   "%.3f m circle (chord error %.2g)",
                   side ? "right" : "left", worst_wrist, radius, worst_circle);
    }
}

static void test_unreachable(const poise_body *b) {
    unsigned seed = 5;
    double worst_far = 0, worst_near = 0, worst_line = 0;
    for (int i = 0; i < 500; i++) {
        poise_pose p;
        random_torso(b, &p, &seed);
        int side = i & 1, sh = shoulder_of(side);
        poise_fk fk;
        poise_fk_compute(b, &p, &fk);
        const poise_xform collar = fk.joint[sh - 1];
        double maxr, minr;
        poise_vec3 S;
        poise_arm_reach(b, side, &collar, poise_v3(0, 0, 0), &S, &maxr, &minr);
        poise_vec3 dir = poise_v3_normalize(poise_v3(srand1(&seed), srand1(&seed), srand1(&seed)));
        double far = maxr + 0.5 * urand(&seed) + 1e-3;
        poise_arm_result r;
        poise_arm_solve_target(b, side, &collar, poise_v3_madd(S, dir, far), 0.3, &p, &r);
        poise_fk_compute(b, &p, &fk);
        CHECK(!r.reachable, "far target flagged");
        worst_far = fmax(worst_far, fabs(r.distance - (far - maxr)));
        /* Arm straight, pointing at the target: wrist on the line. */
        poise_vec3 w = poise_v3_sub(fk.joint[sh + 2].pos, S);
        worst_line = fmax(worst_line, poise_v3_norm(poise_v3_cross(w, dir)));
        double near = minr * urand(&seed) * 0.99;
        poise_arm_solve_target(b, side, &collar, poise_v3_madd(S, dir, near), 0.3, &p, &r);
        CHECK(!r.reachable, "too-near target flagged");
        worst_near = fmax(worst_near, fabs(r.distance - (minr - near)));
    }
    CHECK(worst_far < 1e-9, "far: closest distance = d - reach: %.3g", worst_far);
    CHECK(worst_line < 1e-9, "far: straight arm points at the target: %.3g", worst_line);
    CHECK(worst_near < 1e-9, "near: closest distance = min reach - d: %.3g", worst_near);
    check_note("unreachable targets: reported distance exact to %.2g m (far) and %.2g m (near, "
               "elbow at its flexion limit)",
               worst_far, worst_near);
}

static void test_free(const poise_body *b) {
    poise_pose p;
    poise_pose_rest(b, &p);
    poise_fk fk;
    poise_fk_compute(b, &p, &fk);
    for (int side = 0; side < 2; side++) {
        int sh = shoulder_of(side);
        const poise_xform collar = fk.joint[sh - 1];
        poise_arm_free prm = {0.4, 0.3, 1.0, 0.0};
        poise_arm_result r0, r1;
        poise_arm_solve_free(b, side, &collar, &prm, &p, &r0);
        double sx = side ? -1 : 1;
        CHECK(fabs(p.angle[poise_joint_dof(sh, 2) - 6] - sx * 0.4) < 1e-15 &&
                  fabs(p.angle[poise_joint_dof(sh, 0) - 6] + 0.3) < 1e-15 &&
                  fabs(p.angle[poise_joint_dof(sh + 1, 0) - 6] + 1.0) < 1e-15,
              "free arm: Z = out (mirrored), X = -forward, elbow = -bend");
        CHECK(sx * (r0.elbow.x - r0.shoulder.x) > 0.05, "arm out moves the elbow outward");
        CHECK(r0.wrist.z > r0.elbow.z + 0.05, "bend brings the forearm forward");
        prm.swivel = 0.5;
        poise_arm_solve_free(b, side, &collar, &prm, &p, &r1);
        CHECK(poise_v3_dist(r0.wrist, r1.wrist) < 1e-12, "free swivel keeps the wrist: %.3g",
              poise_v3_dist(r0.wrist, r1.wrist));
        CHECK(sx * (r1.elbow.x - r0.elbow.x) > 0.01, "free swivel lifts the elbow outward");
    }
    check_note("free arm: angles from out/forward/bend, swivel about shoulder-wrist keeps the "
               "wrist");
}

static void bench(const poise_body *b) {
    poise_pose p;
    poise_pose_rest(b, &p);
    poise_fk fk;
    poise_fk_compute(b, &p, &fk);
    poise_xform collar = fk.joint[POISE_COLLAR_L];
    int reps = 200000;
    double sink = 0;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (int i = 0; i < reps; i++) {
        poise_vec3 T = poise_v3(0.3 + 1e-6 * (i & 255), 1.2, 0.4);
        poise_arm_result r;
        poise_arm_solve_target(b, POISE_LEFT, &collar, T, 0.2, &p, &r);
        sink += p.angle[POISE_DOF_SHOULDER_L_X - 6];
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double ns = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / reps;
    check_note("poise_arm_solve_target: %.0f ns per call with result (checksum %.3g)", ns, sink);
}

int main(void) {
    poise_body b;
    poise_body_init(&b, 1.75, NULL);
    test_reach(&b);
    test_swivel(&b);
    test_unreachable(&b);
    test_free(&b);
    bench(&b);
    return check_done();
}
