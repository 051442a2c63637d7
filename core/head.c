/* Head, analytic (paper section 5.4): look-at with a head/eye weight. See
 * poise/head.h. */
#include "poise/head.h"

#include <math.h>

#include "ik_util.h"

void poise_head_options_default(poise_head_options *opt) {
    opt->neck_share = 0.4;
}

static double vec_angle(poise_vec3 a, poise_vec3 b) {
    return atan2(poise_v3_norm(poise_v3_cross(a, b)), poise_v3_dot(a, b));
}

/* Sets a 3-DOF joint from a local rotation: of the two ZXY solutions the one
 * least outside the limits, then clamped. Returns how many DOFs were clamped. */
static int set_joint_clamped(poise_pose *pose, int joint, poise_quat q) {
    double best[3], lo[3], hi[3]; /* z, x, y */
    int dof[3], clamped = 0;
    ik_zxy_within_limits(q, joint, best, lo, hi, dof);
    for (int i = 0; i < 3; i++) {
        double v = best[i];
        if (v < lo[i]) v = lo[i], clamped++;
        if (v > hi[i]) v = hi[i], clamped++;
        pose->angle[dof[i] - 6] = v;
    }
    return clamped;
}

/* Forward axis turned from f0 toward d by the fraction w of the angle between
 * them (great circle); about `up` when they are opposite (only for the report:
 * the aimed direction is never opposite f0, see aim_direction). */
static poise_vec3 blend_direction(poise_vec3 f0, poise_vec3 d, double w, poise_vec3 up) {
    poise_vec3 k = poise_v3_cross(f0, d);
    double s = poise_v3_norm(k), th = atan2(s, poise_v3_dot(f0, d));
    if (th < 1e-15) return d;
    k = s > 1e-12 ? poise_v3_scale(k, 1.0 / s) : up;
    return poise_quat_rotate(poise_quat_axis_angle(k, w * th), f0);
}

/* World head orientation with forward axis z, kept upright against up0; the
 * rest orientation O0 turned by the shortest rotation when z is along up0. */
static poise_quat upright_frame(poise_vec3 z, poise_vec3 up0, poise_quat O0) {
    poise_vec3 x = poise_v3_cross(up0, z);
    double n = poise_v3_norm(x);
    if (n < 1e-9) {
        poise_vec3 f0 = poise_quat_rotate(O0, poise_v3(0, 0, 1));
        return poise_quat_mul(poise_quat_from_to(f0, z), O0);
    }
    x = poise_v3_scale(x, 1.0 / n);
    poise_vec3 y = poise_v3_cross(z, x);
    poise_mat3 R = {{x.x, y.x, z.x, x.y, y.y, z.y, x.z, y.z, z.z}};
    return poise_mat3_to_quat(R);
}

/* The look-around range, measured in the rest head frame: yaw (about its +Y,
 * + toward its +X) up to yaw_hi to the left and yaw_lo (< 0) to the right,
 * elevation (+ up) within [elev_lo, elev_hi]. */
typedef struct reach_cone {
    double yaw_lo, yaw_hi, elev_lo, elev_hi;
} reach_cone;

/* Largest turn t >= 0 (in the direction sign) that the neck (share s of it) and
 * the head (the rest) can add to their rest angles n0, h0 on one axis. */
static double capacity(double s, double n0, double nlim, double h0, double hlim, double sign) {
    double c = 1e300;
    if (s > 0) c = fmin(c, sign * (nlim - n0) / s);
    if (s < 1) c = fmin(c, sign * (hlim - h0) / (1 - s));
    return c > 0 ? c : 0;
}

/* Pure yaw and pure pitch split as neck share s / head 1 - s and added to the
 * rest neck/head angles reach the limits at these turns (an estimate for mixed
 * turns: the final clamp is kept as a guard). Capped so that a return zone
 * remains behind the head (yaw) and around the rest up/down axis (pitch). */
static reach_cone look_range(const poise_pose *pose, double s) {
    double nlo, nhi, hlo, hhi;
    const double *a = pose->angle;
    double ny = a[POISE_DOF_NECK_Y - 6], hy = a[POISE_DOF_HEAD_Y - 6];
    double nx = a[POISE_DOF_NECK_X - 6], hx = a[POISE_DOF_HEAD_X - 6];
    reach_cone c;
    const double yaw_cap = 150 * POISE_DEG, elev_cap = 60 * POISE_DEG;
    poise_dof_limits(POISE_DOF_NECK_Y, &nlo, &nhi);
    poise_dof_limits(POISE_DOF_HEAD_Y, &hlo, &hhi);
    c.yaw_hi = fmin(yaw_cap, capacity(s, ny, nhi, hy, hhi, 1));
    c.yaw_lo = -fmin(yaw_cap, capacity(s, ny, nlo, hy, hlo, -1));
    /* Looking up is -X (positive X flexes forward). */
    poise_dof_limits(POISE_DOF_NECK_X, &nlo, &nhi);
    poise_dof_limits(POISE_DOF_HEAD_X, &hlo, &hhi);
    c.elev_hi = fmin(elev_cap, capacity(s, nx, nlo, hx, hlo, -1));
    c.elev_lo = -fmin(elev_cap, capacity(s, nx, nhi, hx, hhi, 1));
    return c;
}

/* Yaw actually aimed for a requested yaw a in (-pi, pi]: a itself within
 * [lo, hi]; over the sector behind the head, from hi round to lo, it swings
 * from one limit to the other, so the aim is a continuous function of the
 * point all the way round instead of flipping from one shoulder to the other.
 * The swing is a cubic in the angle t across the sector, halfway between linear
 * and smoothstep: it leaves the limits at half the mean rate (a hard turn-back
 * would be abrupt) and peaks at 1.25 times it (smoothstep's 1.5 would make the
 * DOF steps of a sweep larger). */
static double yaw_aimed(double a, double lo, double hi) {
    if (a >= lo && a <= hi) return a;
    double t = (a > hi ? a - hi : a + 2 * POISE_PI - hi) / (2 * POISE_PI - hi + lo);
    return hi + (lo - hi) * (t + 0.5 * t * (1 - t) * (2 * t - 1));
}

/* The direction the look-at aims for, given the unit direction d to the point
 * (world): d itself when it is within the look-around range (exact aim);
 * otherwise the nearby direction in range, continuous in d (yaw pulled in as
 * above; elevation clamped, and toward the rest up/down axis the yaw fades to
 * 0 so nothing depends on the ill-defined azimuth there). Never opposite the
 * rest forward axis and never along the rest up axis, so the great-circle
 * blend and the upright frame are continuous too. *pulled = 1 when changed. */
static poise_vec3 aim_direction(poise_quat O0, poise_vec3 d, const reach_cone *c, int *pulled) {
    poise_vec3 l = poise_quat_rotate(poise_quat_conj(O0), d);
    double yaw = atan2(l.x, l.z), elev = atan2(l.y, hypot(l.x, l.z));
    double y2 = yaw_aimed(yaw, c->yaw_lo, c->yaw_hi), e2 = elev;
    if (elev > c->elev_hi) {
        e2 = c->elev_hi;
        y2 *= 1 - (elev - c->elev_hi) / (0.5 * POISE_PI - c->elev_hi);
    } else if (elev < c->elev_lo) {
        e2 = c->elev_lo;
        y2 *= 1 - (c->elev_lo - elev) / (0.5 * POISE_PI + c->elev_lo);
    }
    *pulled = y2 != yaw || e2 != elev;
    if (!*pulled) return d;
    poise_vec3 l2 = poise_v3(cos(e2) * sin(y2), sin(e2), cos(e2) * cos(y2));
    return poise_quat_rotate(O0, l2);
}

void poise_head_look_at(const poise_body *b, const poise_xform *chest, poise_vec3 point, double w,
                        const poise_head_options *opt, poise_pose *pose, poise_head_result *res) {
    double share = opt ? opt->neck_share : 0.4;
    share = share < 0 ? 0 : share > 1 ? 1 : share;
    w = w < 0 ? 0 : w > 1 ? 1 : w;
    poise_head_result r = {0};
    const poise_vec3 Np = poise_xform_apply(*chest, b->offset[POISE_NECK]);
    const poise_quat Nw0 = poise_quat_mul(chest->rot, poise_pose_joint_rotation(pose, POISE_NECK));
    const poise_quat O0 = poise_quat_mul(Nw0, poise_pose_joint_rotation(pose, POISE_HEAD));
    const poise_vec3 f0 = poise_quat_rotate(O0, poise_v3(0, 0, 1));
    const poise_vec3 up0 = poise_quat_rotate(O0, poise_v3(0, 1, 0));
    poise_vec3 Hp = poise_v3_add(Np, poise_quat_rotate(Nw0, b->offset[POISE_HEAD]));
    poise_vec3 to = poise_v3_sub(point, Hp);
    if (poise_v3_norm(to) < 1e-9 || w == 0) {
        if (res) {
            r.rest_angle = poise_v3_norm(to) < 1e-9 ? 0 : vec_angle(f0, to);
            r.gaze_error = r.rest_angle;
            *res = r;
        }
        return;
    }
    const reach_cone cone = look_range(pose, share);
    int pulled;
    /* Pass 1: the aimed head from the rest head position, shared out to the neck. */
    poise_vec3 aim = aim_direction(O0, poise_v3_normalize(to), &cone, &pulled);
    poise_vec3 dw = blend_direction(f0, aim, w, up0);
    poise_quat Ow = upright_frame(dw, up0, O0);
    poise_quat D = poise_quat_mul(Ow, poise_quat_conj(O0));
    poise_quat Nw = poise_quat_mul(poise_quat_slerp(poise_quat_identity(), D, share), Nw0);
    r.clamped +=
        set_joint_clamped(pose, POISE_NECK, poise_quat_mul(poise_quat_conj(chest->rot), Nw));
    Nw = poise_quat_mul(chest->rot, poise_pose_joint_rotation(pose, POISE_NECK));
    /* Pass 2: aim again from where the neck put the head joint; the head takes
     * the rest exactly. */
    Hp = poise_v3_add(Np, poise_quat_rotate(Nw, b->offset[POISE_HEAD]));
    to = poise_v3_sub(point, Hp);
    if (poise_v3_norm(to) < 1e-9) to = poise_v3_sub(point, poise_v3_madd(Hp, f0, -1e-3));
    poise_vec3 d = poise_v3_normalize(to);
    aim = aim_direction(O0, d, &cone, &pulled);
    dw = blend_direction(f0, aim, w, up0);
    Ow = upright_frame(dw, up0, O0);
    r.clamped += set_joint_clamped(pose, POISE_HEAD, poise_quat_mul(poise_quat_conj(Nw), Ow));
    if (res) {
        poise_quat O = poise_quat_mul(Nw, poise_pose_joint_rotation(pose, POISE_HEAD));
        poise_vec3 fa = poise_quat_rotate(O, poise_v3(0, 0, 1));
        r.rest_angle = vec_angle(f0, d);
        r.gaze_error = vec_angle(fa, d);
        r.out_of_range = pulled;
        /* Requested: w of the way along the great circle to d itself. */
        r.limit_error = pulled ? vec_angle(fa, blend_direction(f0, d, w, up0)) : vec_angle(fa, dw);
        *res = r;
    }
}
