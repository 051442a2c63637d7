/* Arms, analytic (paper section 5.3). See poise/arms.h. */
#include "poise/arms.h"

#include <math.h>

static int shoulder_joint(int side) {
    return side == POISE_RIGHT ? POISE_SHOULDER_R : POISE_SHOULDER_L;
}

/* Rotation taking the orthonormal pair (l1, l2) to (w1, w2). */
static poise_quat pair_rotation(poise_vec3 l1, poise_vec3 l2, poise_vec3 w1, poise_vec3 w2) {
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

static double wrap_pi(double a) {
    while (a > POISE_PI)
        a -= 2 * POISE_PI;
    while (a <= -POISE_PI)
        a += 2 * POISE_PI;
    return a;
}

static double excess(double v, double lo, double hi) {
    return v < lo ? lo - v : v > hi ? v - hi : 0.0;
}

/* Writes the shoulder's local rotation q as X/Y/Z angles, choosing of the two
 * equivalent ZXY solutions the one least outside the limits (ties: the smaller
 * angles). Returns the remaining excess (rad). */
static double set_shoulder(poise_pose *pose, int sh, poise_quat q) {
    double e[3]; /* z, x, y */
    poise_quat_to_euler(q, POISE_ORDER_ZXY, e);
    double alt[3] = {wrap_pi(e[0] + POISE_PI), wrap_pi(POISE_PI - e[1]), wrap_pi(e[2] + POISE_PI)};
    int dx = poise_joint_dof(sh, 0), dy = poise_joint_dof(sh, 1), dz = poise_joint_dof(sh, 2);
    double lo[3], hi[3]; /* in z, x, y order */
    poise_dof_limits(dz, &lo[0], &hi[0]);
    poise_dof_limits(dx, &lo[1], &hi[1]);
    poise_dof_limits(dy, &lo[2], &hi[2]);
    double v0 = 0, v1 = 0, m0 = 0, m1 = 0;
    for (int i = 0; i < 3; i++) {
        v0 += excess(e[i], lo[i], hi[i]), v1 += excess(alt[i], lo[i], hi[i]);
        m0 += fabs(e[i]), m1 += fabs(alt[i]);
    }
    const double *best = (v1 < v0 - 1e-12 || (fabs(v1 - v0) <= 1e-12 && m1 < m0)) ? alt : e;
    pose->angle[dz - 6] = best[0];
    pose->angle[dx - 6] = best[1];
    pose->angle[dy - 6] = best[2];
    return v1 < v0 ? v1 : v0;
}

static void elbow_range(int side, double *max_flex, double *min_flex) {
    double lo, hi;
    poise_dof_limits(side == POISE_RIGHT ? POISE_DOF_ELBOW_R_X : POISE_DOF_ELBOW_L_X, &lo, &hi);
    *max_flex = -lo;                /* flexion is negative X */
    *min_flex = hi < 0 ? -hi : 0.0; /* straight when the range allows it */
}

double poise_arm_reach(const poise_body *b, int side, const poise_xform *collar, poise_vec3 target,
                       poise_vec3 *shoulder, double *max_reach, double *min_reach) {
    int sh = shoulder_joint(side);
    poise_vec3 S = poise_xform_apply(*collar, b->offset[sh]);
    double a = poise_v3_norm(b->offset[sh + 1]), c = poise_v3_norm(b->offset[sh + 2]);
    double fmax_, fmin_;
    elbow_range(side, &fmax_, &fmin_);
    if (shoulder) *shoulder = S;
    if (max_reach) *max_reach = sqrt(a * a + c * c + 2 * a * c * cos(fmin_));
    if (min_reach) *min_reach = sqrt(a * a + c * c + 2 * a * c * cos(fmax_));
    return poise_v3_dist(S, target);
}

/* Fills the result from the written pose (world positions by the arm's own
 * forward kinematics from the collar frame). */
static void arm_result(const poise_body *b, int sh, const poise_xform *collar,
                       const poise_pose *pose, poise_arm_result *res) {
    poise_xform S = {poise_quat_mul(collar->rot, poise_pose_joint_rotation(pose, sh)),
                     poise_xform_apply(*collar, b->offset[sh])};
    poise_xform E = {poise_quat_mul(S.rot, poise_pose_joint_rotation(pose, sh + 1)),
                     poise_xform_apply(S, b->offset[sh + 1])};
    res->shoulder = S.pos;
    res->elbow = E.pos;
    res->wrist = poise_xform_apply(E, b->offset[sh + 2]);
}

void poise_arm_solve_target(const poise_body *b, int side, const poise_xform *collar,
                            poise_vec3 target, double swivel, poise_pose *pose,
                            poise_arm_result *res) {
    const int sh = shoulder_joint(side);
    const double sx = side == POISE_RIGHT ? -1.0 : 1.0;
    double dmax, dmin;
    poise_vec3 S;
    double d = poise_arm_reach(b, side, collar, target, &S, &dmax, &dmin);
    double max_flex, min_flex;
    elbow_range(side, &max_flex, &min_flex);
    const double a = poise_v3_norm(b->offset[sh + 1]), c = poise_v3_norm(b->offset[sh + 2]);
    poise_vec3 down = poise_quat_rotate(collar->rot, poise_v3(0, -1, 0));
    poise_vec3 back = poise_quat_rotate(collar->rot, poise_v3(0, 0, -1));
    poise_vec3 ax = d > 1e-12 ? poise_v3_scale(poise_v3_sub(target, S), 1.0 / d) : down;

    /* Elbow flexion from the (clamped) distance, law of cosines. */
    double de = d < dmin ? dmin : d > dmax ? dmax : d;
    double cf = (de * de - a * a - c * c) / (2 * a * c);
    double flex = acos(cf > 1 ? 1 : cf < -1 ? -1 : cf);
    if (flex > max_flex) flex = max_flex;
    if (flex < min_flex) flex = min_flex;
    /* Shoulder angle between the upper arm and the shoulder->wrist axis, from
     * the flexion itself (exact at the straight and clamped ends). */
    double alpha = atan2(c * sin(flex), a + c * cos(flex));

    /* Swivel reference: the hanging arm's elbow direction (back) carried to the
     * axis by the shortest rotation from the hanging direction. */
    poise_vec3 rho = poise_quat_rotate(poise_quat_from_to(down, ax), back);
    rho = poise_v3_normalize(poise_v3_madd(rho, ax, -poise_v3_dot(rho, ax)));
    rho = poise_quat_rotate(poise_quat_axis_angle(ax, sx * swivel), rho);

    poise_vec3 up_arm =
        poise_v3_add(poise_v3_scale(ax, cos(alpha)), poise_v3_scale(rho, sin(alpha)));
    poise_vec3 hinge = poise_v3_normalize(poise_v3_cross(ax, rho));
    poise_vec3 l_arm = poise_v3_normalize(b->offset[sh + 1]);
    poise_quat U = pair_rotation(poise_v3(1, 0, 0), l_arm, hinge, up_arm);

    double viol = set_shoulder(pose, sh, poise_quat_mul(poise_quat_conj(collar->rot), U));
    pose->angle[poise_joint_dof(sh + 1, 0) - 6] = -flex;
    if (res) {
        arm_result(b, sh, collar, pose, res);
        res->shoulder_target = d;
        res->distance = poise_v3_dist(res->wrist, target);
        res->reachable = d >= dmin - 1e-12 && d <= dmax + 1e-12;
        res->limit_violation = viol;
    }
}

void poise_arm_solve_free(const poise_body *b, int side, const poise_xform *collar,
                          const poise_arm_free *p, poise_pose *pose, poise_arm_result *res) {
    const int sh = shoulder_joint(side);
    const double sx = side == POISE_RIGHT ? -1.0 : 1.0;
    double max_flex, min_flex;
    elbow_range(side, &max_flex, &min_flex);
    double flex = p->bend < min_flex ? min_flex : p->bend > max_flex ? max_flex : p->bend;
    int dx = poise_joint_dof(sh, 0), dy = poise_joint_dof(sh, 1), dz = poise_joint_dof(sh, 2);
    pose->angle[dz - 6] = sx * p->out;
    pose->angle[dx - 6] = -p->forward;
    pose->angle[dy - 6] = 0;
    pose->angle[poise_joint_dof(sh + 1, 0) - 6] = -flex;
    double viol = 0;
    if (p->swivel != 0) {
        /* Swivel the arm triangle about the shoulder->wrist axis. */
        poise_quat L = poise_pose_joint_rotation(pose, sh);
        poise_vec3 w_local = poise_v3_add(
            b->offset[sh + 1],
            poise_quat_rotate(poise_pose_joint_rotation(pose, sh + 1), b->offset[sh + 2]));
        poise_vec3 ax =
            poise_v3_normalize(poise_quat_rotate(poise_quat_mul(collar->rot, L), w_local));
        poise_quat U = poise_quat_mul(poise_quat_axis_angle(ax, sx * p->swivel),
                                      poise_quat_mul(collar->rot, L));
        viol = set_shoulder(pose, sh, poise_quat_mul(poise_quat_conj(collar->rot), U));
    } else {
        double lo, hi;
        poise_dof_limits(dz, &lo, &hi);
        viol += excess(pose->angle[dz - 6], lo, hi);
        poise_dof_limits(dx, &lo, &hi);
        viol += excess(pose->angle[dx - 6], lo, hi);
    }
    if (res) {
        arm_result(b, sh, collar, pose, res);
        res->reachable = 1;
        res->distance = 0;
        res->shoulder_target = poise_v3_dist(res->shoulder, res->wrist);
        res->limit_violation = viol;
    }
}
