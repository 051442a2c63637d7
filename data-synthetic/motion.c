/* Built-in procedural motions: plans (feet, pelvis, COM target, upper body) solved
 * with analytic leg IK and a quasi-static balance loop. */
#include "motion.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char *const kind_names[POISE_MOTION_KIND_COUNT] = {"idle", "reach", "crouch",
                                                                "step", "turn",  "rom"};

const char *poise_motion_kind_name(int kind) {
    return kind >= 0 && kind < POISE_MOTION_KIND_COUNT ? kind_names[kind] : "?";
}

int poise_motion_kind_from_name(const char *name) {
    for (int k = 0; k < POISE_MOTION_KIND_COUNT; k++)
        if (!strcmp(kind_names[k], name)) return k;
    return -1;
}

void poise_motion_segment_default(poise_motion_segment *seg, int kind) {
    memset(seg, 0, sizeof *seg);
    seg->kind = kind;
    seg->duration = 3.0;
    seg->amplitude = 1.0;
    seg->side = POISE_LEFT;
    seg->length = 0.35;
    seg->angle = 60.0 * POISE_DEG;
    if (kind == POISE_MOTION_ROM) seg->duration = 10.0;
}

void poise_motion_free(poise_motion *m) {
    free(m->segments);
    free(m->poses);
    memset(m, 0, sizeof *m);
}

double poise_motion_duration(const poise_motion *m) {
    if (m->poses) return m->nposes > 1 ? (m->nposes - 1) * m->frame_time : 0.0;
    double T = 0;
    for (int i = 0; i < m->nsegments; i++)
        T += m->segments[i].duration;
    return T;
}

/* ---- smooth profiles ---- */

static double clamp01(double x) {
    return x < 0 ? 0 : x > 1 ? 1 : x;
}
/* C2 ease 0 -> 1 (smootherstep). */
static double ease(double x) {
    x = clamp01(x);
    return x * x * x * (x * (6 * x - 15) + 10);
}
/* Bump 0 -> 1 -> 0 over [0, 1] with zero slope at both ends. */
static double bump(double x) {
    x = clamp01(x);
    double s = sin(POISE_PI * x);
    return s * s;
}
/* Fade-in/out envelope over a segment of length T: 1 except within `r` seconds
 * of either end. */
static double envelope(double tau, double T, double r) {
    if (r > 0.5 * T) r = 0.5 * T;
    return ease(tau / r) * ease((T - tau) / r);
}

/* ---- plans ---- */

/* Where the feet are planted between segments. */
typedef struct stance {
    double x[2], z[2]; /* ankle ground position (world x, z) per side */
    double yaw[2];     /* foot heading, radians (0 = facing +Z, + = to the left) */
} stance;

typedef struct plan {
    double fx[2], fz[2], fyaw[2], lift[2]; /* foot placement + lift above the floor */
    double fpitch[2], froll[2];            /* lifted foot: about its X (toes down +), Z */
    double heading;                        /* pelvis yaw */
    double drop;                           /* pelvis lowering from standing, metres */
    double com_x, com_z;                   /* desired COM ground projection */
    double angle[POISE_ANGLE_COUNT];       /* upper body; legs are solved */
} plan;

static void set(plan *p, int dof, double v) {
    p->angle[dof - 6] = v;
}
static void add(plan *p, int dof, double v) {
    p->angle[dof - 6] += v;
}

static double mid_yaw(const stance *s) {
    return 0.5 * (s->yaw[0] + s->yaw[1]);
}

static void stance_initial(const poise_body *b, stance *s) {
    for (int k = 0; k < 2; k++) {
        s->x[k] = b->offset[k ? POISE_HIP_R : POISE_HIP_L].x;
        s->z[k] = 0;
        s->yaw[k] = 0;
    }
}

/* Stance after a segment. */
static void stance_after(const poise_motion_segment *g, const stance *s0, stance *s1) {
    *s1 = *s0;
    if (g->kind == POISE_MOTION_STEP) {
        double h = mid_yaw(s0);
        for (int k = 0; k < 2; k++)
            s1->x[k] += g->length * sin(h), s1->z[k] += g->length * cos(h);
    } else if (g->kind == POISE_MOTION_TURN) {
        double cx = 0.5 * (s0->x[0] + s0->x[1]), cz = 0.5 * (s0->z[0] + s0->z[1]);
        double c = cos(g->angle), sn = sin(g->angle);
        for (int k = 0; k < 2; k++) {
            double dx = s0->x[k] - cx, dz = s0->z[k] - cz;
            /* rotation about +Y: (x, z) -> (x cos + z sin, -x sin + z cos) */
            s1->x[k] = cx + dx * c + dz * sn;
            s1->z[k] = cz - dx * sn + dz * c;
            s1->yaw[k] = s0->yaw[k] + g->angle;
        }
    }
}

/* Neutral upper body: arms slightly away from the trunk, elbows slightly bent. */
static void neutral(plan *p, const stance *s) {
    memset(p, 0, sizeof *p);
    for (int k = 0; k < 2; k++)
        p->fx[k] = s->x[k], p->fz[k] = s->z[k], p->fyaw[k] = s->yaw[k];
    p->heading = mid_yaw(s);
    p->drop = 0.004;
    p->com_x = 0.5 * (s->x[0] + s->x[1]);
    p->com_z = 0.5 * (s->z[0] + s->z[1]);
    /* COM slightly ahead of the ankles (over the mid-foot). */
    p->com_x += 0.03 * sin(p->heading), p->com_z += 0.03 * cos(p->heading);
    set(p, POISE_DOF_SHOULDER_L_Z, 6 * POISE_DEG);
    set(p, POISE_DOF_SHOULDER_R_Z, -6 * POISE_DEG);
    set(p, POISE_DOF_ELBOW_L_X, -12 * POISE_DEG);
    set(p, POISE_DOF_ELBOW_R_X, -12 * POISE_DEG);
}

/* Moves the COM target towards a foot by fraction w (0..1). */
static void shift_com(plan *p, int side, double w) {
    p->com_x += w * (p->fx[side] - p->com_x);
    p->com_z += w * (p->fz[side] - p->com_z);
}

/* Foot `k` swings from its place in s0 to the one in s1 during [t0, t1]. */
static void swing(plan *p, int k, const stance *s0, const stance *s1, double tau, double t0,
                  double t1, double height) {
    double u = (tau - t0) / (t1 - t0);
    double e = ease(u);
    p->fx[k] = s0->x[k] + e * (s1->x[k] - s0->x[k]);
    p->fz[k] = s0->z[k] + e * (s1->z[k] - s0->z[k]);
    p->fyaw[k] = s0->yaw[k] + e * (s1->yaw[k] - s0->yaw[k]);
    p->lift[k] = height * bump(u);
}

/* Weight on a stance foot around a swing [t0, t1]: ramps up before, down after. */
static double weight_around(double tau, double t0, double t1, double ramp) {
    return ease((tau - (t0 - ramp)) / ramp) * ease(((t1 + ramp) - tau) / ramp);
}

static void plan_segment(const poise_motion_segment *g, const stance *s0, double tau, plan *p) {
    stance s1;
    stance_after(g, s0, &s1);
    neutral(p, s0);
    double T = g->duration, A = g->amplitude, x = tau / T;
    double env = envelope(tau, T, 0.6);
    int sgn = g->side == POISE_LEFT ? 1 : -1; /* +X is the left */
    switch (g->kind) {
    case POISE_MOTION_IDLE: {
        double w = 2 * POISE_PI * tau;
        double sway = A * env * (0.035 * sin(w / 2.6) + 0.01 * sin(w / 1.1));
        double fore = A * env * 0.015 * sin(w / 3.7);
        double h = p->heading;
        p->com_x += sway * cos(h) + fore * sin(h);
        p->com_z += -sway * sin(h) + fore * cos(h);
        add(p, POISE_DOF_CHEST_X, A * env * 2.0 * POISE_DEG * sin(w / 3.3));
        add(p, POISE_DOF_ABDOMEN_Z, -A * env * 2.0 * POISE_DEG * sin(w / 2.6));
        add(p, POISE_DOF_HEAD_Y, A * env * 25 * POISE_DEG * sin(w / 4.1));
        add(p, POISE_DOF_HEAD_X, A * env * 6 * POISE_DEG * sin(w / 2.9));
        add(p, POISE_DOF_SHOULDER_L_X, A * env * 6 * POISE_DEG * sin(w / 3.1));
        add(p, POISE_DOF_SHOULDER_R_X, -A * env * 5 * POISE_DEG * sin(w / 3.4));
        add(p, POISE_DOF_ELBOW_L_X, -A * env * 8 * POISE_DEG * bump(x));
        break;
    }
    case POISE_MOTION_REACH: {
        double r = A * bump(x);
        int sh = g->side == POISE_LEFT ? POISE_DOF_SHOULDER_L_X : POISE_DOF_SHOULDER_R_X;
        int el = g->side == POISE_LEFT ? POISE_DOF_ELBOW_L_X : POISE_DOF_ELBOW_R_X;
        add(p, sh, -85 * POISE_DEG * r);                /* arm forward and up */
        add(p, sh + 2, -sgn * 10 * POISE_DEG * r);      /* towards the midline */
        add(p, el, 4 * POISE_DEG * r);                  /* nearly straight */
        add(p, POISE_DOF_ABDOMEN_X, 8 * POISE_DEG * r); /* trunk flexes forward */
        add(p, POISE_DOF_CHEST_X, 10 * POISE_DEG * r);
        add(p, POISE_DOF_CHEST_Y, -sgn * 12 * POISE_DEG * r); /* turns the reaching side forward */
        add(p, POISE_DOF_HEAD_X, 8 * POISE_DEG * r);
        add(p, POISE_DOF_COLLAR_L_Y + (g->side == POISE_LEFT ? 0 : 9), -sgn * 8 * POISE_DEG * r);
        break;
    }
    case POISE_MOTION_CROUCH: {
        double c = A * bump(x);
        p->drop += 0.24 * c;
        add(p, POISE_DOF_ABDOMEN_X, 18 * POISE_DEG * c);
        add(p, POISE_DOF_CHEST_X, 10 * POISE_DEG * c);
        add(p, POISE_DOF_NECK_X, -12 * POISE_DEG * c);
        add(p, POISE_DOF_HEAD_X, -10 * POISE_DEG * c);
        add(p, POISE_DOF_SHOULDER_L_X, -50 * POISE_DEG * c);
        add(p, POISE_DOF_SHOULDER_R_X, -50 * POISE_DEG * c);
        add(p, POISE_DOF_ELBOW_L_X, -25 * POISE_DEG * c);
        add(p, POISE_DOF_ELBOW_R_X, -25 * POISE_DEG * c);
        break;
    }
    case POISE_MOTION_STEP: {
        int lead = g->side, trail = 1 - lead;
        /* lead foot swings in [0.25, 0.5] T, the trailing foot in [0.65, 0.9] T. */
        double a0 = 0.25 * T, a1 = 0.5 * T, b0 = 0.65 * T, b1 = 0.9 * T, ramp = 0.18 * T;
        stance mid = *s0;
        mid.x[lead] = s1.x[lead], mid.z[lead] = s1.z[lead];
        if (tau < b0 - 1e-12) {
            swing(p, lead, s0, &mid, tau < a0 ? a0 : tau > a1 ? a1 : tau, a0, a1, 0.08);
        } else {
            p->fx[lead] = s1.x[lead], p->fz[lead] = s1.z[lead];
            swing(p, trail, &mid, &s1, tau > b1 ? b1 : tau, b0, b1, 0.08);
        }
        /* The COM target follows the feet: centre of the current feet, pulled to the
         * stance foot around each swing. */
        p->com_x = 0.5 * (p->fx[0] + p->fx[1]) + 0.03 * sin(p->heading);
        p->com_z = 0.5 * (p->fz[0] + p->fz[1]) + 0.03 * cos(p->heading);
        shift_com(p, trail, 0.85 * weight_around(tau, a0, a1, ramp));
        shift_com(p, lead, 0.85 * weight_around(tau, b0, b1, ramp));
        /* Arms swing opposite to the legs. */
        double sw = sin(POISE_PI * ease(x)) * 12 * POISE_DEG;
        add(p, lead == POISE_LEFT ? POISE_DOF_SHOULDER_R_X : POISE_DOF_SHOULDER_L_X, -sw);
        add(p, lead == POISE_LEFT ? POISE_DOF_SHOULDER_L_X : POISE_DOF_SHOULDER_R_X, sw * 0.6);
        break;
    }
    case POISE_MOTION_TURN: {
        /* The foot on the turning side pivots first. */
        int first = g->angle >= 0 ? POISE_LEFT : POISE_RIGHT, second = 1 - first;
        double a0 = 0.2 * T, a1 = 0.45 * T, b0 = 0.6 * T, b1 = 0.85 * T, ramp = 0.15 * T;
        stance mid = *s0;
        mid.x[first] = s1.x[first], mid.z[first] = s1.z[first], mid.yaw[first] = s1.yaw[first];
        if (tau < b0 - 1e-12) {
            swing(p, first, s0, &mid, tau < a0 ? a0 : tau > a1 ? a1 : tau, a0, a1, 0.05);
        } else {
            p->fx[first] = mid.x[first], p->fz[first] = mid.z[first];
            p->fyaw[first] = mid.yaw[first];
            swing(p, second, &mid, &s1, tau > b1 ? b1 : tau, b0, b1, 0.05);
        }
        p->heading = s0->yaw[0] * 0.5 + s0->yaw[1] * 0.5 + g->angle * ease((tau - a0) / (b1 - a0));
        p->com_x = 0.5 * (p->fx[0] + p->fx[1]) + 0.03 * sin(p->heading);
        p->com_z = 0.5 * (p->fz[0] + p->fz[1]) + 0.03 * cos(p->heading);
        shift_com(p, second, 0.85 * weight_around(tau, a0, a1, ramp));
        shift_com(p, first, 0.85 * weight_around(tau, b0, b1, ramp));
        /* The head leads the turn. */
        add(p, POISE_DOF_HEAD_Y, 0.25 * g->angle * bump(x));
        add(p, POISE_DOF_CHEST_Y, 0.1 * g->angle * bump(x));
        break;
    }
    case POISE_MOTION_ROM: {
        /* The calibration warm-up of a capture session: every joint in turn through
         * a comfortable range, at rates that differ per DOF so no two move in
         * lock-step (which would leave their centres and the tags' placements
         * confounded). Phases of the segment: arms [0, 0.3], trunk, neck and head
         * [0.3, 0.5], left leg lifted [0.5, 0.75], right leg [0.75, 1]; it starts
         * from the neutral stance, with every range easing in (the wrists are
         * within 0.6 degrees of it for the first 0.1 s of a 10 s segment). */
        double u = clamp01(x / 0.3), wa = A * bump(u);
        double two_pi = 2 * POISE_PI;
        for (int k = 0; k < 2; k++) {
            double sg = k ? -1 : 1, ph = k ? 0.7 : 0; /* mirror Y/Z on the right, offset phase */
            int sh = k ? POISE_DOF_SHOULDER_R_X : POISE_DOF_SHOULDER_L_X;
            int el = k ? POISE_DOF_ELBOW_R_X : POISE_DOF_ELBOW_L_X;
            int wr = k ? POISE_DOF_WRIST_R_X : POISE_DOF_WRIST_L_X;
            int co = k ? POISE_DOF_COLLAR_R_Y : POISE_DOF_COLLAR_L_Y;
            add(p, sh, -60 * POISE_DEG * wa * (0.5 - 0.5 * cos(two_pi * 1.0 * u + ph)));
            add(p, sh + 1, sg * 35 * POISE_DEG * wa * sin(two_pi * 1.5 * u + ph));
            add(p, sh + 2, sg * 50 * POISE_DEG * wa * (0.5 - 0.5 * cos(two_pi * 2.0 * u + ph)));
            add(p, el, -80 * POISE_DEG * wa * (0.5 - 0.5 * cos(two_pi * 2.5 * u + ph)));
            add(p, wr, 45 * POISE_DEG * wa * sin(two_pi * 3.0 * u + ph));
            add(p, wr + 1, sg * 50 * POISE_DEG * wa * sin(two_pi * 2.0 * u + 0.4 + ph));
            add(p, wr + 2, sg * 20 * POISE_DEG * wa * sin(two_pi * 3.5 * u + 1.1 + ph));
            add(p, co, sg * 12 * POISE_DEG * wa * sin(two_pi * 1.0 * u + 0.3 + ph));
            add(p, co + 1, sg * 15 * POISE_DEG * wa * (0.5 - 0.5 * cos(two_pi * 1.5 * u + ph)));
        }
        double v = clamp01((x - 0.3) / 0.2), wt = A * bump(v);
        add(p, POISE_DOF_ABDOMEN_X, 15 * POISE_DEG * wt * (0.5 - 0.5 * cos(two_pi * 1.0 * v)));
        add(p, POISE_DOF_ABDOMEN_Z, 8 * POISE_DEG * wt * sin(two_pi * 1.5 * v));
        add(p, POISE_DOF_CHEST_Y, 18 * POISE_DEG * wt * sin(two_pi * 1.0 * v + 0.5));
        add(p, POISE_DOF_CHEST_Z, 8 * POISE_DEG * wt * sin(two_pi * 2.0 * v + 0.2));
        add(p, POISE_DOF_NECK_X, 18 * POISE_DEG * wt * sin(two_pi * 2.0 * v));
        add(p, POISE_DOF_NECK_Z, 12 * POISE_DEG * wt * sin(two_pi * 1.5 * v + 0.8));
        add(p, POISE_DOF_HEAD_X, 22 * POISE_DEG * wt * sin(two_pi * 3.0 * v + 0.4));
        add(p, POISE_DOF_HEAD_Y, 45 * POISE_DEG * wt * sin(two_pi * 1.0 * v + 0.2));
        add(p, POISE_DOF_HEAD_Z, 15 * POISE_DEG * wt * sin(two_pi * 2.5 * v + 1.3));
        for (int k = 0; k < 2; k++) {
            double a0 = k ? 0.75 : 0.5, w = clamp01((x - a0) / 0.25);
            double sg = k ? -1 : 1, lift = A * bump(clamp01((w - 0.15) / 0.7));
            /* Weight over the other foot before the lift, back after. */
            shift_com(p, 1 - k, 0.92 * ease(w / 0.15) * ease((1 - w) / 0.15));
            p->lift[k] = 0.16 * lift;
            p->fz[k] += 0.12 * lift * sin(POISE_PI * clamp01((w - 0.15) / 0.7));
            p->fx[k] += sg * 0.06 * lift * sin(two_pi * clamp01((w - 0.15) / 0.7));
            p->fyaw[k] += sg * 20 * POISE_DEG * lift * sin(two_pi * 1.5 * w);
            p->fpitch[k] = POISE_DEG * lift * (8 + 24 * sin(two_pi * 2.0 * w + 0.3));
            p->froll[k] = sg * 15 * POISE_DEG * lift * sin(two_pi * 2.5 * w + 0.9);
        }
        break;
    }
    default:
        break;
    }
}

/* ---- solving a plan ---- */

/* Analytic leg IK: hip (3 DOF), knee (X), ankle (Z*X) such that the ankle joint is
 * at A with world orientation Qf. Assumes the thigh and shank offsets point along
 * -Y of their parents (true for the canonical body). Returns the hip-ankle
 * distance deficit (> 0 when the foot was out of reach and the knee is straight). */
static void solve_leg(const poise_body *b, poise_pose *pose, int side, poise_vec3 H, poise_quat Qp,
                      poise_vec3 A, poise_quat Qf) {
    int hip = side ? POISE_HIP_R : POISE_HIP_L;
    double L1 = poise_v3_norm(b->offset[hip + 1]), L2 = poise_v3_norm(b->offset[hip + 2]);
    poise_vec3 p = poise_quat_rotate(poise_quat_conj(Qf), poise_v3_sub(H, A));
    double d2 = poise_v3_dot(p, p);
    double c = (d2 - L1 * L1 - L2 * L2) / (2 * L1 * L2);
    c = c > 1 ? 1 : c < -1 ? -1 : c;
    double k = acos(c);
    double qy = L2 + L1 * cos(k), qz = -L1 * sin(k);
    double sz = p.x / qy;
    sz = sz > 1 ? 1 : sz < -1 ? -1 : sz;
    double az = asin(sz);
    double ax = atan2(qz, qy * cos(az)) - atan2(p.z, p.y);
    while (ax > POISE_PI)
        ax -= 2 * POISE_PI;
    while (ax < -POISE_PI)
        ax += 2 * POISE_PI;
    poise_quat ankle = poise_quat_mul(poise_quat_about(2, az), poise_quat_about(0, ax));
    poise_quat shank = poise_quat_mul(Qf, poise_quat_conj(ankle));
    poise_quat thigh = poise_quat_mul(shank, poise_quat_about(0, -k));
    poise_pose_set_joint_rotation(pose, hip, poise_quat_mul(poise_quat_conj(Qp), thigh));
    pose->angle[poise_joint_dof(hip + 1, 0) - 6] = k;
    pose->angle[poise_joint_dof(hip + 2, 0) - 6] = ax;
    pose->angle[poise_joint_dof(hip + 2, 2) - 6] = az;
}

static poise_quat yaw_quat(double yaw) {
    return poise_quat_about(1, yaw);
}

/* Lowers the pelvis so each leg is at most 99.3% extended (knees about 7 deg). */
static void cap_pelvis_height(const poise_body *b, const plan *pl, const poise_vec3 A[2],
                              double rest_y, poise_pose *pose) {
    double y = rest_y - pl->drop;
    for (int k = 0; k < 2; k++) {
        int hip = k ? POISE_HIP_R : POISE_HIP_L;
        double Lmax =
            0.993 * (poise_v3_norm(b->offset[hip + 1]) + poise_v3_norm(b->offset[hip + 2]));
        poise_vec3 off = poise_quat_rotate(pose->root_rot, b->offset[hip]);
        double dx = pose->root_pos.x + off.x - A[k].x, dz = pose->root_pos.z + off.z - A[k].z;
        double h2 = Lmax * Lmax - dx * dx - dz * dz;
        double ymax = A[k].y + (h2 > 0 ? sqrt(h2) : 0) - off.y;
        if (ymax < y) y = ymax;
    }
    pose->root_pos.y = y;
}

/* Solves the plan into a pose: pelvis height capped so both feet stay reachable
 * with bent knees, pelvis shifted until the COM projects on the target. */
static void solve_plan(const poise_body *b, const plan *pl, poise_pose *pose) {
    poise_pose_rest(b, pose);
    memcpy(pose->angle, pl->angle, sizeof pose->angle);
    pose->root_rot = yaw_quat(pl->heading);
    double ankle_h = -b->monitor[0][POISE_MON_HEEL].y;
    poise_vec3 A[2];
    poise_quat Qf[2];
    for (int k = 0; k < 2; k++) {
        A[k] = poise_v3(pl->fx[k], ankle_h + pl->lift[k], pl->fz[k]);
        Qf[k] = poise_quat_mul(
            yaw_quat(pl->fyaw[k]),
            poise_quat_mul(poise_quat_about(0, pl->fpitch[k]), poise_quat_about(2, pl->froll[k])));
    }
    double rest_y = b->offset[POISE_PELVIS].y;
    pose->root_pos = poise_v3(pl->com_x, rest_y - pl->drop, pl->com_z);
    for (int it = 0; it < 16; it++) {
        cap_pelvis_height(b, pl, A, rest_y, pose);
        poise_fk fk;
        poise_fk_compute(b, pose, &fk);
        for (int k = 0; k < 2; k++) {
            int hip = k ? POISE_HIP_R : POISE_HIP_L;
            solve_leg(b, pose, k, fk.joint[hip].pos, pose->root_rot, A[k], Qf[k]);
        }
        poise_fk_compute(b, pose, &fk);
        poise_vec3 com = poise_body_com(b, &fk);
        double ex = pl->com_x - com.x, ez = pl->com_z - com.z;
        pose->root_pos.x += ex, pose->root_pos.z += ez;
        if (fabs(ex) < 1e-6 && fabs(ez) < 1e-6 && it >= 2) break;
    }
    /* Final height cap and leg solve at the final pelvis position: the feet are
     * exact and the legs never snap straight. */
    cap_pelvis_height(b, pl, A, rest_y, pose);
    poise_fk fk;
    poise_fk_compute(b, pose, &fk);
    for (int k = 0; k < 2; k++) {
        int hip = k ? POISE_HIP_R : POISE_HIP_L;
        solve_leg(b, pose, k, fk.joint[hip].pos, pose->root_rot, A[k], Qf[k]);
    }
}

static int sample_recorded(const poise_motion *m, double t, poise_pose *out) {
    double f = t / m->frame_time;
    if (f <= 0) {
        *out = m->poses[0];
        return 0;
    }
    if (f >= m->nposes - 1) {
        *out = m->poses[m->nposes - 1];
        return 0;
    }
    int i = (int)floor(f);
    double u = f - i;
    const poise_pose *a = &m->poses[i], *b = &m->poses[i + 1];
    if (u == 0) {
        *out = *a;
        return 0;
    }
    out->root_pos = poise_v3_lerp(a->root_pos, b->root_pos, u);
    out->root_rot = poise_quat_slerp(a->root_rot, b->root_rot, u);
    for (int d = 0; d < POISE_ANGLE_COUNT; d++)
        out->angle[d] = a->angle[d] + u * (b->angle[d] - a->angle[d]);
    return 0;
}

int poise_motion_sample(const poise_motion *m, const poise_body *b, double t, poise_pose *out,
                        poise_error *err) {
    if (m->poses && m->nposes > 0) return sample_recorded(m, t, out);
    if (m->nsegments <= 0) return poise_error_set(err, "motion has no segments");
    stance s;
    stance_initial(b, &s);
    double t0 = 0;
    if (t < 0) t = 0;
    for (int i = 0; i < m->nsegments; i++) {
        const poise_motion_segment *g = &m->segments[i];
        if (t <= t0 + g->duration || i == m->nsegments - 1) {
            double tau = t - t0;
            if (tau > g->duration) tau = g->duration;
            plan p;
            plan_segment(g, &s, tau, &p);
            solve_plan(b, &p, out);
            return 0;
        }
        stance next;
        stance_after(g, &s, &next);
        s = next;
        t0 += g->duration;
    }
    return 0;
}
