/* Small helpers shared by the analytic zones (lower_body.c, arms.c, head.c):
 * angle wrapping, a rotation from two frames, and writing a 3-DOF joint's
 * rotation as the ZXY Euler solution that best respects its limits. Internal
 * to core (not installed). */
#ifndef POISE_IK_UTIL_H
#define POISE_IK_UTIL_H

#include <math.h>

#include "poise/body.h"

/* a wrapped into (-pi, pi]. */
static inline double ik_wrap_pi(double a) {
    while (a > POISE_PI)
        a -= 2 * POISE_PI;
    while (a <= -POISE_PI)
        a += 2 * POISE_PI;
    return a;
}

/* How far v lies outside [lo, hi] (0 inside). */
static inline double ik_excess(double v, double lo, double hi) {
    return v < lo ? lo - v : v > hi ? v - hi : 0.0;
}

/* Rotation taking the orthonormal pair (l1, l2) to (w1, w2): W * L^T with the
 * third columns completed by cross products. Inputs must be unit and
 * orthogonal. */
static inline poise_quat ik_pair_rotation(poise_vec3 l1, poise_vec3 l2, poise_vec3 w1,
                                          poise_vec3 w2) {
    poise_vec3 l3 = poise_v3_cross(l1, l2), w3 = poise_v3_cross(w1, w2);
    poise_vec3 L[3] = {l1, l2, l3}, W[3] = {w1, w2, w3};
    poise_mat3 R;
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            double s = 0;
            for (int k = 0; k < 3; k++)
                s += poise_v3_get(W[k], r) * poise_v3_get(L[k], c);
            R.m[3 * r + c] = s;
        }
    return poise_mat3_to_quat(R);
}

/* The local rotation q of 3-DOF joint `joint` as ZXY Euler angles (out: z, x,
 * y, radians): of the two equivalent solutions the one least outside the
 * joint's limits (ties: the smaller angles). lo/hi receive the limits in the
 * same z, x, y order, dof the DOF indices. Returns the solution's excess (sum
 * over the three angles, rad). */
static inline double ik_zxy_within_limits(poise_quat q, int joint, double out[3], double lo[3],
                                          double hi[3], int dof[3]) {
    double e[3];
    poise_quat_to_euler(q, POISE_ORDER_ZXY, e);
    double alt[3] = {ik_wrap_pi(e[0] + POISE_PI), ik_wrap_pi(POISE_PI - e[1]),
                     ik_wrap_pi(e[2] + POISE_PI)};
    dof[0] = poise_joint_dof(joint, 2), dof[1] = poise_joint_dof(joint, 0);
    dof[2] = poise_joint_dof(joint, 1);
    double v0 = 0, v1 = 0, m0 = 0, m1 = 0;
    for (int i = 0; i < 3; i++) {
        poise_dof_limits(dof[i], &lo[i], &hi[i]);
        v0 += ik_excess(e[i], lo[i], hi[i]), v1 += ik_excess(alt[i], lo[i], hi[i]);
        m0 += fabs(e[i]), m1 += fabs(alt[i]);
    }
    int use_alt = v1 < v0 - 1e-12 || (fabs(v1 - v0) <= 1e-12 && m1 < m0);
    for (int i = 0; i < 3; i++)
        out[i] = use_alt ? alt[i] : e[i];
    return use_alt ? v1 : v0;
}

#endif
