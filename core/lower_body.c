/* Lower body, analytic (paper section 5.1 and appendix). See poise/lower_body.h
 * and docs/analytic-ik.md for the geometry. */
#include "poise/lower_body.h"

#include <math.h>

#include "ik_util.h"

void poise_lower_body_options_default(poise_lb_options *opt) {
    opt->tradeoff = POISE_LB_KNEES_EXACT;
    opt->knee_weight = 1.0;
    opt->fallback_angle = 5.0 * POISE_DEG;
    opt->pelvis_yaw_world = 0;
}

static int hip_joint(int side) {
    return side == POISE_RIGHT ? POISE_HIP_R : POISE_HIP_L;
}

/* Unit component of v perpendicular to unit n, or fallback when v is (nearly)
 * parallel to n. */
static poise_vec3 perp_unit(poise_vec3 v, poise_vec3 n, poise_vec3 fallback) {
    poise_vec3 p = poise_v3_madd(v, n, -poise_v3_dot(v, n));
    double len = poise_v3_norm(p);
    if (len < 1e-12) {
        p = poise_v3_madd(fallback, n, -poise_v3_dot(fallback, n));
        len = poise_v3_norm(p);
        if (len < 1e-12) {
            poise_vec3 a = fabs(n.x) < 0.9 ? poise_v3(1, 0, 0) : poise_v3(0, 1, 0);
            p = poise_v3_cross(n, a);
            len = poise_v3_norm(p);
        }
    }
    return poise_v3_scale(p, 1.0 / len);
}

/* Ankle -> hip vector in the shank (knee) frame for a knee angle given by its
 * cosine and sine: -(off_ankle + Rx(-knee) off_knee). */
static poise_vec3 leg_vector_cs(const poise_body *b, int side, double c, double s) {
    int hip = hip_joint(side);
    poise_vec3 k = b->offset[hip + 1], a = b->offset[hip + 2];
    return poise_v3(-(a.x + k.x), -(a.y + k.y * c + k.z * s), -(a.z - k.y * s + k.z * c));
}

static poise_vec3 leg_vector(const poise_body *b, int side, double knee) {
    return leg_vector_cs(b, side, cos(knee), sin(knee));
}

double poise_leg_length(const poise_body *b, int side, double knee) {
    return poise_v3_norm(leg_vector(b, side, knee));
}

static void knee_range(int side, double *lo, double *hi) {
    poise_dof_limits(side == POISE_RIGHT ? POISE_DOF_KNEE_R_X : POISE_DOF_KNEE_L_X, lo, hi);
}

double poise_leg_knee_for_length(const poise_body *b, int side, double length) {
    int hip = hip_joint(side);
    double lt = poise_v3_norm(b->offset[hip + 1]), ls = poise_v3_norm(b->offset[hip + 2]);
    double lo, hi;
    knee_range(side, &lo, &hi);
    double c = (length * length - lt * lt - ls * ls) / (2.0 * lt * ls);
    if (c > 1.0) c = 1.0;
    if (c < -1.0) c = -1.0;
    double k = acos(c);
    return k > hi ? hi : k;
}

void poise_lower_body_neutral_ankle(const poise_body *b, int side, double knee, double *ankle_x,
                                    double *ankle_z) {
    poise_vec3 w = leg_vector(b, side, knee);
    /* Rx(-ax) w has no Z component when ax = atan2(w.z, w.y). */
    *ankle_x = atan2(w.z, w.y);
    *ankle_z = 0.0;
}

/* Ankle joint local rotation R = Rz(az) * Rx(ax). */
static poise_quat ankle_rotation(double ax, double az) {
    return poise_quat_mul(poise_quat_about(2, az), poise_quat_about(0, ax));
}

/* Ankle angles that turn the leg vector w (shank frame) onto u (foot frame):
 * Rx(-ax) * Rz(-az) * w = u * |w| / |u|. Returns 1 when the sideways component
 * was out of reach of the ankle Z (clamped). */
static int solve_ankle(poise_vec3 w, poise_vec3 u, double *ax, double *az) {
    double un = poise_v3_norm(u), wn = poise_v3_norm(w);
    if (un > 1e-300) u = poise_v3_scale(u, wn / un);
    /* beta = -az: w.x cos(beta) - w.y sin(beta) = u.x, i.e. R cos(beta + g) = u.x. */
    double R = hypot(w.x, w.y), g = atan2(w.y, w.x);
    double c = R > 1e-300 ? u.x / R : 0.0;
    int clamped = 0;
    if (c > 1.0) c = 1.0, clamped = 1;
    if (c < -1.0) c = -1.0, clamped = 1;
    double a = acos(c);
    double b1 = ik_wrap_pi(a - g), b2 = ik_wrap_pi(-a - g);
    double beta = fabs(b1) <= fabs(b2) ? b1 : b2;
    /* v = Rz(beta) w; Rx(alpha) turns (v.y, v.z) onto (u.y, u.z). */
    double vy = w.x * sin(beta) + w.y * cos(beta), vz = w.z;
    double alpha = ik_wrap_pi(atan2(u.z, u.y) - atan2(vz, vy));
    *az = -beta;
    *ax = -alpha;
    return clamped;
}

/* Ankle-line frame A (pelvis yaw reference). */
static poise_quat ankle_line_frame(const poise_xform foot[2], int world) {
    if (world) return poise_quat_identity();
    poise_vec3 d = poise_v3_sub(foot[POISE_LEFT].pos, foot[POISE_RIGHT].pos);
    d.y = 0;
    if (poise_v3_norm(d) < 1e-9) {
        /* Feet on one spot: average of the feet's horizontal X axes. */
        d = poise_v3_add(poise_quat_rotate(foot[0].rot, poise_v3(1, 0, 0)),
                         poise_quat_rotate(foot[1].rot, poise_v3(1, 0, 0)));
        d.y = 0;
        if (poise_v3_norm(d) < 1e-9) return poise_quat_identity();
    }
    d = poise_v3_normalize(d);
    /* Yaw about world Y taking +X onto d: cos(yaw) = d.x, sin(yaw) = -d.z, by
     * half-angle formulas (no trigonometry). */
    double ch = sqrt(fmax(0.0, 0.5 * (1.0 + d.x))), sh = sqrt(fmax(0.0, 0.5 * (1.0 - d.x)));
    if (-d.z < 0) sh = -sh;
    poise_quat q = {ch, 0, sh, 0};
    return poise_quat_normalize(q);
}

static poise_quat pelvis_desired(poise_quat A, double px, double py, double pz) {
    poise_quat q = poise_quat_mul(A, poise_quat_about(1, py));
    q = poise_quat_mul(q, poise_quat_about(2, pz));
    return poise_quat_mul(q, poise_quat_about(0, px));
}

static int count_outside(const poise_pose *pose) {
    static const int dofs[] = {POISE_DOF_HIP_L_X,  POISE_DOF_HIP_L_Y,   POISE_DOF_HIP_L_Z,
                               POISE_DOF_KNEE_L_X, POISE_DOF_ANKLE_L_X, POISE_DOF_ANKLE_L_Z,
                               POISE_DOF_HIP_R_X,  POISE_DOF_HIP_R_Y,   POISE_DOF_HIP_R_Z,
                               POISE_DOF_KNEE_R_X, POISE_DOF_ANKLE_R_X, POISE_DOF_ANKLE_R_Z};
    int n = 0;
    for (unsigned i = 0; i < sizeof dofs / sizeof dofs[0]; i++) {
        double lo, hi, a = pose->angle[dofs[i] - 6];
        poise_dof_limits(dofs[i], &lo, &hi);
        n += a < lo - 1e-12 || a > hi + 1e-12;
    }
    return n;
}

void poise_lower_body_solve(const poise_body *b, const poise_lb_input *in,
                            const poise_lb_options *opt, poise_pose *pose, poise_lb_result *res) {
    poise_lb_options defaults;
    if (!opt) {
        poise_lower_body_options_default(&defaults);
        opt = &defaults;
    }
    const int rs = in->root == POISE_RIGHT ? POISE_RIGHT : POISE_LEFT, fs = 1 - rs;
    const int rhip = hip_joint(rs), fhip = hip_joint(fs);
    const poise_xform *rfoot = &in->foot[rs], *ffoot = &in->foot[fs];
    poise_lb_result r = {0};

    /* 1. Root leg from the foot up: ankle = neutral + balance offsets. */
    double kr = in->knee[rs];
    poise_vec3 w_root = leg_vector(b, rs, kr);
    double rax = atan2(w_root.z, w_root.y) + in->ankle_offset_x; /* neutral + offset */
    double raz = in->ankle_offset_z;
    poise_quat rshank = poise_quat_mul(rfoot->rot, poise_quat_conj(ankle_rotation(rax, raz)));
    poise_quat rthigh = poise_quat_mul(rshank, poise_quat_about(0, -kr));
    poise_vec3 p_rh = poise_v3_add(rfoot->pos, poise_quat_rotate(rshank, w_root));

    /* 2. Desired pelvis and the hip vector it implies. */
    poise_quat A = ankle_line_frame(in->foot, opt->pelvis_yaw_world);
    poise_quat Pd = pelvis_desired(A, in->pelvis_x, in->pelvis_y, in->pelvis_z);
    poise_vec3 h_local = poise_v3_sub(b->offset[fhip], b->offset[rhip]);
    const double B = poise_v3_norm(h_local);
    poise_vec3 hl = poise_v3_scale(h_local, 1.0 / B);
    poise_vec3 hd = poise_quat_rotate(Pd, hl);

    /* Free leg length C from the tradeoff. */
    poise_vec3 p_fa = ffoot->pos;
    poise_vec3 to_ankle = poise_v3_sub(p_fa, p_rh);
    const double d = poise_v3_norm(to_ankle);
    poise_vec3 n = d > 1e-12 ? poise_v3_scale(to_ankle, 1.0 / d) : poise_v3(0, -1, 0);
    double kf_req = in->knee[fs];
    double C_knee = poise_leg_length(b, fs, kf_req);
    double C = C_knee;
    if (opt->tradeoff != POISE_LB_KNEES_EXACT) {
        double C_pel = poise_v3_dist(poise_v3_madd(p_rh, hd, B), p_fa);
        double w = opt->tradeoff == POISE_LB_PELVIS_EXACT ? 0.0 : opt->knee_weight;
        if (w < 0) w = 0;
        if (w > 1) w = 1;
        C = w * C_knee + (1.0 - w) * C_pel;
    }
    double klo, khi;
    knee_range(fs, &klo, &khi);
    const double Cmax = poise_v3_norm(leg_vector_cs(b, fs, 1.0, 0.0));
    const double Cmin = poise_leg_length(b, fs, khi);
    double lo = fabs(d - B), hi = d + B;
    if (lo < Cmin) lo = Cmin;
    if (hi > Cmax) hi = Cmax;
    poise_vec3 p_fh;
    double kf;
    if (lo <= hi) {
        if (C < lo) C = lo;
        if (C > hi) C = hi;
        kf = fabs(C - C_knee) <= 1e-12 ? kf_req : poise_leg_knee_for_length(b, fs, C);
        /* 3. The circle of valid free hips: centre at a1 along n from the root
         * hip, radius rc, in the plane normal to n. */
        double a1 = d > 1e-12 ? (d * d + B * B - C * C) / (2.0 * d) : 0.0;
        double rc2 = B * B - a1 * a1, rc = rc2 > 0 ? sqrt(rc2) : 0.0;
        poise_vec3 c = poise_v3_madd(p_rh, n, a1);
        double hn = poise_v3_dot(hd, n);
        poise_vec3 X;
        if (hn * a1 > 0 && fabs(hn) >= sin(opt->fallback_angle)) {
            X = poise_v3_madd(p_rh, hd, a1 / hn); /* ray meets the plane */
        } else {
            poise_vec3 E = poise_v3_madd(p_rh, hd, B); /* project the end point */
            X = poise_v3_madd(E, n, -poise_v3_dot(poise_v3_sub(E, c), n));
            r.fallback_used = 1;
        }
        /* Closest point of the circle (a degenerate X at the centre takes the
         * desired forward direction). */
        poise_vec3 radial =
            perp_unit(poise_v3_sub(X, c), n, poise_quat_rotate(Pd, poise_v3(0, 0, 1)));
        p_fh = poise_v3_madd(c, radial, rc);
    } else {
        /* Free ankle out of reach for any free knee: the closest reach has the
         * circle shrunk to a point on the line through the root hip. */
        if (Cmax < lo) {
            C = Cmax;
            p_fh = poise_v3_madd(p_rh, n, B);
            r.free_reach_error = fabs(d - B) - Cmax;
        } else {
            C = Cmin;
            p_fh = poise_v3_madd(p_rh, n, -B);
            r.free_reach_error = Cmin - (d + B);
        }
        kf = poise_leg_knee_for_length(b, fs, C);
    }

    /* 4. Pelvis: X along the achieved hip vector, up from the desired pelvis. */
    poise_vec3 hw = poise_v3_normalize(poise_v3_sub(p_fh, p_rh));
    poise_vec3 l2 = perp_unit(poise_v3(0, 1, 0), hl, poise_v3(0, 0, 1));
    poise_vec3 up_d = poise_quat_rotate(Pd, l2);
    poise_vec3 w2 = perp_unit(up_d, hw, poise_quat_rotate(Pd, poise_v3(0, 0, 1)));
    poise_quat P = ik_pair_rotation(hl, l2, hw, w2);
    pose->root_rot = P;
    pose->root_pos = poise_v3_sub(p_rh, poise_quat_rotate(P, b->offset[rhip]));

    /* 5. Hips from the thighs; the free leg built up from its foot. */
    poise_pose_set_joint_rotation(pose, rhip, poise_quat_mul(poise_quat_conj(P), rthigh));
    pose->angle[poise_joint_first_dof(rhip + 1) - 6] = kr;
    pose->angle[poise_joint_dof(rhip + 2, 0) - 6] = rax;
    pose->angle[poise_joint_dof(rhip + 2, 2) - 6] = raz;

    poise_vec3 u = poise_quat_rotate(poise_quat_conj(ffoot->rot), poise_v3_sub(p_fh, p_fa));
    double fax, faz;
    r.ankle_clamped = solve_ankle(leg_vector(b, fs, kf), u, &fax, &faz);
    poise_quat fshank = poise_quat_mul(ffoot->rot, poise_quat_conj(ankle_rotation(fax, faz)));
    poise_quat fthigh = poise_quat_mul(fshank, poise_quat_about(0, -kf));
    poise_pose_set_joint_rotation(pose, fhip, poise_quat_mul(poise_quat_conj(P), fthigh));
    pose->angle[poise_joint_first_dof(fhip + 1) - 6] = kf;
    pose->angle[poise_joint_dof(fhip + 2, 0) - 6] = fax;
    pose->angle[poise_joint_dof(fhip + 2, 2) - 6] = faz;

    if (res) {
        r.free_knee = kf;
        r.free_knee_changed = fabs(kf - kf_req) > 1e-9;
        r.pelvis_error = poise_quat_angle_between(P, Pd);
        double e[3];
        poise_quat_to_euler(poise_quat_mul(poise_quat_conj(A), P), POISE_ORDER_YZX, e);
        r.pelvis_achieved[0] = e[2], r.pelvis_achieved[1] = e[0], r.pelvis_achieved[2] = e[1];
        r.limits_exceeded = count_outside(pose);
        *res = r;
    }
}

void poise_lower_body_feet(const poise_body *b, const poise_pose *pose, poise_xform foot[2]) {
    poise_fk fk;
    poise_fk_compute(b, pose, &fk);
    foot[POISE_LEFT] = fk.joint[POISE_ANKLE_L];
    foot[POISE_RIGHT] = fk.joint[POISE_ANKLE_R];
}

void poise_lower_body_read(const poise_body *b, const poise_pose *pose, int root,
                           const poise_lb_options *opt, poise_lb_input *in) {
    poise_lower_body_feet(b, pose, in->foot);
    in->root = root == POISE_RIGHT ? POISE_RIGHT : POISE_LEFT;
    in->knee[POISE_LEFT] = pose->angle[POISE_DOF_KNEE_L_X - 6];
    in->knee[POISE_RIGHT] = pose->angle[POISE_DOF_KNEE_R_X - 6];
    int ank = in->root == POISE_RIGHT ? POISE_ANKLE_R : POISE_ANKLE_L;
    double nx, nz;
    poise_lower_body_neutral_ankle(b, in->root, in->knee[in->root], &nx, &nz);
    in->ankle_offset_x = pose->angle[poise_joint_dof(ank, 0) - 6] - nx;
    in->ankle_offset_z = pose->angle[poise_joint_dof(ank, 2) - 6] - nz;
    poise_quat A = ankle_line_frame(in->foot, opt ? opt->pelvis_yaw_world : 0);
    double e[3];
    poise_quat_to_euler(poise_quat_mul(poise_quat_conj(A), pose->root_rot), POISE_ORDER_YZX, e);
    in->pelvis_y = e[0], in->pelvis_z = e[1], in->pelvis_x = e[2];
}
