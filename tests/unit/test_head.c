/* Head look-at: w = 1 aims the head's +Z exactly at the point (checked by full
 * FK), w = 0.5 turns it exactly half way (angle measure), w = 0 keeps the
 * torso's neck/head angles; no roll is added; the neck takes about its share;
 * a target behind the head hits the limits and the error is reported
 * correctly; a timing figure. */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include <stdlib.h>
#include <time.h>

#include "check.h"
#include "poise/head.h"

static double urand(unsigned *s) {
    *s = *s * 1664525u + 1013904223u;
    return (*s >> 8) / 16777216.0;
}
static double srand1(unsigned *s) {
    return 2.0 * urand(s) - 1.0;
}

static double vec_angle(poise_vec3 a, poise_vec3 b) {
    return atan2(poise_v3_norm(poise_v3_cross(a, b)), poise_v3_dot(a, b));
}

/* Random torso with the spine classes' kind of neck/head angles, and a gaze
 * point in front of the face (yaw +-55 deg, pitch +-30 deg, 0.4-3 m). */
static void scene(const poise_body *b, unsigned *seed, poise_pose *p, poise_vec3 *point) {
    poise_pose_rest(b, p);
    p->root_rot = poise_quat_about(1, srand1(seed));
    p->angle[POISE_DOF_CHEST_X - 6] = 0.2 * srand1(seed);
    p->angle[POISE_DOF_ABDOMEN_Z - 6] = 0.1 * srand1(seed);
    p->angle[POISE_DOF_NECK_X - 6] = 0.1 * srand1(seed);
    p->angle[POISE_DOF_NECK_Z - 6] = 0.05 * srand1(seed);
    p->angle[POISE_DOF_HEAD_X - 6] = 0.1 * srand1(seed);
    poise_fk fk;
    poise_fk_compute(b, p, &fk);
    poise_xform H = fk.joint[POISE_HEAD];
    double yaw = 55 * POISE_DEG * srand1(seed), pitch = 30 * POISE_DEG * srand1(seed);
    double dist = 0.4 + 2.6 * urand(seed);
    poise_vec3 dir = poise_v3(sin(yaw) * cos(pitch), sin(pitch), cos(yaw) * cos(pitch));
    *point = poise_v3_madd(H.pos, poise_quat_rotate(H.rot, dir), dist);
}

static void test_weights(const poise_body *b) {
    unsigned seed = 17;
    int n = 3000;
    double worst1 = 0, worst_half = 0, worst_half2 = 0, worst_roll = 0, worst_w0 = 0;
    double share_lo = 1, share_hi = 0;
    int clamped = 0;
    for (int i = 0; i < n; i++) {
        poise_pose base, p;
        poise_vec3 point;
        scene(b, &seed, &base, &point);
        poise_fk fk;
        poise_fk_compute(b, &base, &fk);
        poise_xform chest = fk.joint[POISE_CHEST];
        poise_vec3 f0 = poise_quat_rotate(fk.joint[POISE_HEAD].rot, poise_v3(0, 0, 1));
        poise_vec3 up0 = poise_quat_rotate(fk.joint[POISE_HEAD].rot, poise_v3(0, 1, 0));
        poise_head_result r;
        /* w = 1 */
        p = base;
        poise_head_look_at(b, &chest, point, 1.0, NULL, &p, &r);
        poise_fk_compute(b, &p, &fk);
        poise_vec3 fa = poise_quat_rotate(fk.joint[POISE_HEAD].rot, poise_v3(0, 0, 1));
        poise_vec3 d = poise_v3_sub(point, fk.joint[POISE_HEAD].pos);
        clamped += r.clamped > 0;
        if (!r.clamped) {
            worst1 = fmax(worst1, vec_angle(fa, d));
            /* Upright: the head's X axis stays perpendicular to the rest up. */
            poise_vec3 xa = poise_quat_rotate(fk.joint[POISE_HEAD].rot, poise_v3(1, 0, 0));
            worst_roll = fmax(worst_roll, fabs(poise_v3_dot(xa, up0)));
            /* Neck share of the total turn (approximate: the neck's turn moves
             * the head joint, the head then finishes exactly). */
            double neck = poise_quat_angle_between(
                poise_quat_identity(),
                poise_quat_mul(poise_quat_conj(poise_pose_joint_rotation(&base, POISE_NECK)),
                               poise_pose_joint_rotation(&p, POISE_NECK)));
            double turn = vec_angle(f0, fa);
            if (turn > 0.3) {
                share_lo = fmin(share_lo, neck / turn);
                share_hi = fmax(share_hi, neck / turn);
            }
        }
        /* w = 0.5: half way, from both ends. */
        p = base;
        poise_head_look_at(b, &chest, point, 0.5, NULL, &p, &r);
        poise_fk_compute(b, &p, &fk);
        fa = poise_quat_rotate(fk.joint[POISE_HEAD].rot, poise_v3(0, 0, 1));
        d = poise_v3_sub(point, fk.joint[POISE_HEAD].pos);
        if (!r.clamped) {
            double rest = vec_angle(f0, d);
            worst_half = fmax(worst_half, fabs(vec_angle(fa, d) - 0.5 * rest));
            worst_half2 = fmax(worst_half2, fabs(vec_angle(f0, fa) - 0.5 * rest));
            CHECK(fabs(r.gaze_error - vec_angle(fa, d)) < 1e-9, "reported gaze error");
        }
        /* w = 0: the torso's angles stay. */
        p = base;
        poise_head_look_at(b, &chest, point, 0.0, NULL, &p, &r);
        for (int k = POISE_DOF_NECK_X; k <= POISE_DOF_HEAD_Z; k++)
            worst_w0 = fmax(worst_w0, fabs(p.angle[k - 6] - base.angle[k - 6]));
    }
    CHECK(worst1 < 1e-9, "w = 1 aims +Z at the point: worst %.3g rad", worst1);
    CHECK(worst_half < 1e-9 && worst_half2 < 1e-9, "w = 0.5 half way: %.3g / %.3g rad", worst_half,
          worst_half2);
    CHECK(worst_w0 == 0, "w = 0 keeps the rest: %.3g", worst_w0);
    CHECK(worst_roll < 1e-9, "no roll added: |x . up0| <= %.3g", worst_roll);
    CHECK(share_lo > 0.3 && share_hi < 0.5, "neck takes about 0.4 of the turn: %.3f..%.3f",
          share_lo, share_hi);
    check_note("%d gaze points in front of the face (yaw +-55, pitch +-30 deg, random torso): "
               "w = 1 error <= %.2g rad; w = 0.5 off half way by <= %.2g rad; upright to %.2g; "
               "neck share %.3f..%.3f (0.4 asked); clamped in %d",
               n, worst1, fmax(worst_half, worst_half2), worst_roll, share_lo, share_hi, clamped);
}

static void test_limits(const poise_body *b) {
    poise_pose p;
    poise_pose_rest(b, &p);
    poise_fk fk;
    poise_fk_compute(b, &p, &fk);
    poise_xform chest = fk.joint[POISE_CHEST];
    /* Straight behind the head: neck 60 + head 70 deg of yaw cannot turn 180. */
    poise_vec3 point = poise_v3_add(fk.joint[POISE_HEAD].pos, poise_v3(0.2, 0, -2));
    poise_head_result r;
    poise_head_look_at(b, &chest, point, 1.0, NULL, &p, &r);
    poise_fk_compute(b, &p, &fk);
    poise_vec3 fa = poise_quat_rotate(fk.joint[POISE_HEAD].rot, poise_v3(0, 0, 1));
    double err = vec_angle(fa, poise_v3_sub(point, fk.joint[POISE_HEAD].pos));
    CHECK(r.clamped > 0 && r.gaze_error > 0.5, "behind: clamped (%d), error %.2f rad", r.clamped,
          r.gaze_error);
    CHECK(fabs(err - r.gaze_error) < 1e-9, "reported error matches FK: %.6f vs %.6f", r.gaze_error,
          err);
    for (int d = POISE_DOF_NECK_X; d <= POISE_DOF_HEAD_Z; d++) {
        double lo, hi;
        poise_dof_limits(d, &lo, &hi);
        CHECK(p.angle[d - 6] >= lo && p.angle[d - 6] <= hi, "%s within limits", poise_dof_name(d));
    }
    check_note("gaze point behind the head: %d DOFs clamped, remaining gaze error %.1f deg",
               r.clamped, r.gaze_error / POISE_DEG);
}

static void bench(const poise_body *b) {
    unsigned seed = 1;
    poise_pose base, p;
    poise_vec3 point;
    scene(b, &seed, &base, &point);
    poise_fk fk;
    poise_fk_compute(b, &base, &fk);
    poise_xform chest = fk.joint[POISE_CHEST];
    int reps = 200000;
    double sink = 0;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (int i = 0; i < reps; i++) {
        p = base;
        poise_head_result r;
        poise_vec3 q = poise_v3(point.x + 1e-6 * (i & 255), point.y, point.z);
        poise_head_look_at(b, &chest, q, 0.7, NULL, &p, &r);
        sink += p.angle[POISE_DOF_HEAD_Y - 6];
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double ns = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / reps;
    check_note("poise_head_look_at: %.0f ns per call with result (checksum %.3g)", ns, sink);
}

int main(void) {
    poise_body b;
    poise_body_init(&b, 1.75, NULL);
    test_weights(&b);
    test_limits(&b);
    bench(&b);
    return check_done();
}
