/* Arms, analytic (paper section 5.3). See poise/arms.h. */
#include "poise/arms.h"

#include <math.h>

#include "ik_util.h"

static int shoulder_joint(int side) {
    return side == POISE_RIGHT ? POISE_SHOULDER_R : POISE_SHOULDER_L;
}

/* Writes the shoulder's local rotation q as X/Y/Z angles, choosing of the two
 * equivalent ZXY solutions the one least outside the limits (ties: the smaller
 * angles). Returns the remaining excess (rad). */
static double set_shoulder(poise_pose *pose, int sh, poise_quat q) {
    double best[3], lo[3], hi[3]; /* z, x, y */
    int dof[3];
    double v = ik_zxy_within_limits(q, sh, best, lo, hi, dof);
    for (int i = 0; i < 3; i++)
        pose->angle[dof[i] - 6] = best[i];
    return v;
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
    poise_quat U = ik_pair_rotation(poise_v3(1, 0, 0), l_arm, hinge, up_arm);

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
        viol += ik_excess(pose->angle[dz - 6], lo, hi);
        poise_dof_limits(dx, &lo, &hi);
        viol += ik_excess(pose->angle[dx - 6], lo, hi);
    }
    if (res) {
        arm_result(b, sh, collar, pose, res);
        res->reachable = 1;
        res->distance = 0;
        res->shoulder_target = poise_v3_dist(res->shoulder, res->wrist);
        res->limit_violation = viol;
    }
}
