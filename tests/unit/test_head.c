/* Head look-at: w = 1 aims the head's +Z exactly at the point (checked by full
 * FK), w = 0.5 turns it exactly half way (angle measure), w = 0 keeps the
 * torso's neck/head angles; no roll is added; the neck takes about its share;
 * a target past the yaw range keeps the head near its limit, one straight
 * behind is pulled back toward the rest and the error is reported correctly;
 * a gaze point swept round the body moves the neck/head continuously; a timing
 * figure. */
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

/* Aim of the head's +Z from the rest pose at point, weight 1; returns the gaze
 * error by FK and fills r. */
static double look(const poise_body *b, poise_pose *p, poise_vec3 point, poise_head_result *r) {
    poise_fk fk;
    poise_fk_compute(b, p, &fk);
    poise_xform chest = fk.joint[POISE_CHEST];
    poise_head_look_at(b, &chest, point, 1.0, NULL, p, r);
    poise_fk_compute(b, p, &fk);
    poise_vec3 fa = poise_quat_rotate(fk.joint[POISE_HEAD].rot, poise_v3(0, 0, 1));
    return vec_angle(fa, poise_v3_sub(point, fk.joint[POISE_HEAD].pos));
}

static void test_limits(const poise_body *b) {
    poise_pose p;
    poise_pose_rest(b, &p);
    poise_fk fk;
    poise_fk_compute(b, &p, &fk);
    poise_vec3 H = fk.joint[POISE_HEAD].pos;
    /* Neck 60 + head 70 deg of yaw, split 0.4 / 0.6: the head's 70 deg is reached
     * at a 116.7 deg turn. 100 deg to the left is within range: exact. */
    poise_head_result r;
    double a = 100 * POISE_DEG;
    double err = look(b, &p, poise_v3_madd(H, poise_v3(sin(a), 0, cos(a)), 2), &r);
    CHECK(err < 1e-9 && !r.out_of_range && !r.clamped, "100 deg left: exact (%.3g rad)", err);
    /* 125 deg: just past the range; the head has begun to swing back but is
     * still near its limit (the yaw crosses the back sector smoothly). */
    poise_pose_rest(b, &p);
    a = 125 * POISE_DEG;
    err = look(b, &p, poise_v3_madd(H, poise_v3(sin(a), 0, cos(a)), 2), &r);
    double head_y = p.angle[POISE_DOF_HEAD_Y - 6], hlo, hhi;
    poise_dof_limits(POISE_DOF_HEAD_Y, &hlo, &hhi);
    CHECK(r.out_of_range && head_y > hhi - 10 * POISE_DEG && head_y <= hhi,
          "125 deg: out of range, head yaw %.1f deg within 10 deg of its %.0f deg limit",
          head_y / POISE_DEG, hhi / POISE_DEG);
    CHECK(fabs(err - r.gaze_error) < 1e-9, "reported error matches FK: %.6f vs %.6f", r.gaze_error,
          err);
    double err125 = err;
    /* Straight behind the head (slightly to the left): neck 60 + head 70 deg of
     * yaw cannot turn 180; the aim returns to near the rest forward. */
    poise_pose_rest(b, &p);
    poise_vec3 point = poise_v3_add(H, poise_v3(0.2, 0, -2));
    err = look(b, &p, point, &r);
    CHECK(r.out_of_range && r.gaze_error > 0.5, "behind: out of range, error %.2f rad",
          r.gaze_error);
    CHECK(fabs(err - r.gaze_error) < 1e-9, "reported error matches FK: %.6f vs %.6f", r.gaze_error,
          err);
    CHECK(fabs(r.limit_error - r.gaze_error) < 1e-9,
          "w = 1: the limit takes the whole remaining error (%.6f vs %.6f)", r.limit_error,
          r.gaze_error);
    for (int d = POISE_DOF_NECK_X; d <= POISE_DOF_HEAD_Z; d++) {
        double lo, hi;
        poise_dof_limits(d, &lo, &hi);
        CHECK(p.angle[d - 6] >= lo && p.angle[d - 6] <= hi, "%s within limits", poise_dof_name(d));
    }
    check_note("gaze 125 deg to the left: head yaw %.1f deg (limit %.0f), error %.1f deg; straight "
               "behind: %d DOFs clamped, head yaw %.1f deg, remaining error %.1f deg",
               head_y / POISE_DEG, hhi / POISE_DEG, err125 / POISE_DEG, r.clamped,
               p.angle[POISE_DOF_HEAD_Y - 6] / POISE_DEG, r.gaze_error / POISE_DEG);
}

/* Continuity: a gaze point swept round the body (360 deg in 1 deg steps, the
 * last step back to the first) at heights from the shins to above the head and
 * at two radii, for weights 1 and 0.6 and several torsos (rest, twisted, bent,
 * tilted: the rest frame and the look-around range change). No neck/head DOF
 * may move more than 3.5 deg between neighbouring points. Within the range a
 * 1 deg step turns the neck about 0.4 deg and the head 0.6 deg; behind the
 * head the yaw swings from one limit to the other over the remaining ~127 deg
 * (at most 1.25 x 233 / 127 = 2.3 deg of turn per deg), and a Y rotation of a
 * joint pitched by x moves its ZXY Euler Y by 1 / cos x times the turn (the
 * rig's Euler order, up to 1.5 at the 60 deg elevation limit). The old
 * look-at flipped from one shoulder to the other (140 deg in one step here). */
typedef struct sweep_stats {
    double worst, worst_in; /* largest DOF change per step: all, within range */
    int steps, out, clamped;
} sweep_stats;

/* One circle of gaze points (radius round centre c at height y), weight w:
 * returns the largest neck/head DOF change between neighbouring points. */
static double sweep_circle(const poise_body *b, const poise_pose *base, const poise_xform *chest,
                           poise_vec3 c, double y, double radius, double w, sweep_stats *st) {
    double prev[6] = {0}, first[6] = {0}, worst = 0;
    for (int deg = 0; deg <= 360; deg++) {
        double a = deg * POISE_DEG;
        poise_vec3 point = poise_v3(c.x + radius * sin(a), y, c.z + radius * cos(a));
        poise_pose p = *base;
        poise_head_result r;
        poise_head_look_at(b, chest, point, w, NULL, &p, &r);
        const double *cur = &p.angle[POISE_DOF_NECK_X - 6];
        double jump = 0;
        for (int k = 0; k < 6; k++) {
            if (deg == 0) first[k] = cur[k];
            jump = fmax(jump, fabs(cur[k] - prev[k]));
            prev[k] = cur[k];
        }
        if (deg == 360) /* back to the start: the same angles */
            for (int k = 0; k < 6; k++)
                CHECK(fabs(cur[k] - first[k]) < 1e-9, "360 deg = 0 deg");
        st->out += r.out_of_range;
        st->clamped += r.clamped > 0;
        if (deg == 0) continue;
        st->steps++;
        worst = fmax(worst, jump);
        if (!r.out_of_range) st->worst_in = fmax(st->worst_in, jump);
    }
    st->worst = fmax(st->worst, worst);
    return worst;
}

static void test_sweep(const poise_body *b) {
    static const double heights[] = {0.3, 0.9, 1.45, 1.65, 2.0, 2.8};
    static const double radii[] = {1.0, 0.35};
    static const double weights[] = {1.0, 0.6};
    sweep_stats st = {0};
    for (int t = 0; t < 4; t++) {
        poise_pose base;
        poise_pose_rest(b, &base);
        double *a = base.angle - 6; /* indexed by DOF */
        if (t == 1)                 /* twisted left: the range is asymmetric */
            a[POISE_DOF_NECK_Y] = a[POISE_DOF_HEAD_Y] = 0.15;
        if (t == 2) /* hunched, head down */
            a[POISE_DOF_CHEST_X] = 0.3, a[POISE_DOF_NECK_X] = 0.2, a[POISE_DOF_HEAD_X] = 0.15;
        if (t == 3) { /* turned, tilted to the side, head back */
            a[POISE_DOF_ABDOMEN_Z] = 0.15, a[POISE_DOF_NECK_Z] = -0.1, a[POISE_DOF_HEAD_X] = -0.2;
            base.root_rot = poise_quat_about(1, 0.7);
        }
        poise_fk fk;
        poise_fk_compute(b, &base, &fk);
        for (size_t h = 0; h < sizeof heights / sizeof heights[0]; h++)
            for (size_t ri = 0; ri < sizeof radii / sizeof radii[0]; ri++)
                for (size_t wi = 0; wi < sizeof weights / sizeof weights[0]; wi++) {
                    double jump =
                        sweep_circle(b, &base, &fk.joint[POISE_CHEST], fk.joint[POISE_PELVIS].pos,
                                     heights[h], radii[ri], weights[wi], &st);
                    CHECK(jump <= 3.5 * POISE_DEG,
                          "torso %d height %.2f radius %.2f w %.1f: %.2f deg jump", t, heights[h],
                          radii[ri], weights[wi], jump / POISE_DEG);
                }
    }
    check_note("gaze swept round the body: %d steps of 1 deg (4 torsos x 6 heights x 2 radii x 2 "
               "weights): largest neck/head DOF change per step %.2f deg (%.2f deg within the "
               "range); %d points out of range, %d with a DOF clamped",
               st.steps, st.worst / POISE_DEG, st.worst_in / POISE_DEG, st.out, st.clamped);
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
    test_sweep(&b);
    bench(&b);
    return check_done();
}
