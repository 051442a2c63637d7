/* The body shape solver: composition of the four zones, balance, and the torso
 * optimisation with reach penalties (paper sections 4-5). See
 * poise/shape_solver.h and docs/shape-solver.md. */
#define _POSIX_C_SOURCE 199309L
#include "poise/shape_solver.h"

#include <math.h>
#include <string.h>
#include <time.h>

#include "poise/penalty.h"

static const char *const amp_names[POISE_AMP_COUNT] = {"sagittal", "coronal",  "transverse",
                                                       "collar_y", "collar_z", "abdomen_x"};

const char *poise_amp_name(int amp) {
    return amp >= 0 && amp < POISE_AMP_COUNT ? amp_names[amp] : "?";
}

void poise_shape_state_reset(poise_shape_state *s) {
    memset(s, 0, sizeof *s);
    poise_balance_state_reset(&s->balance);
}

/* Working state of one solve. */
typedef struct solver {
    const poise_body *body;
    const poise_shape_params *p;
    poise_lb_input lb;
    poise_pose pose; /* the last evaluated pose */
    poise_fk fk;     /* its forward kinematics (complete after eval_full) */
    double amp[POISE_AMP_COUNT];
    double offset[2];
    poise_vec2 target;
    poise_penalty pen[POISE_AMP_COUNT];
    poise_penalty reach_pen[2];
    double max_reach[2];
    int nreach;
    poise_arm_result arm[2];
    poise_head_result head;
    poise_lb_result lbres;
    int pose_evals, obj_evals, balance_evals;
    /* Linear balance prediction for the reach rounds (see predict_setup). */
    int predict;
    double amp0[POISE_AMP_COUNT];
    double K[2][POISE_AMP_COUNT]; /* d offset / d amplitude */
    poise_vec3 S[2][2];           /* d shoulder[side] / d offset[k] */
} solver;

static void torso_from_amps(const poise_torso *base, const double *amp, poise_torso *t) {
    *t = *base;
    t->sagittal = amp[POISE_AMP_SAGITTAL];
    t->coronal = amp[POISE_AMP_CORONAL];
    t->transverse = amp[POISE_AMP_TRANSVERSE];
    t->collar_y = amp[POISE_AMP_COLLAR_Y];
    t->collar_z = amp[POISE_AMP_COLLAR_Z];
    t->abdomen_x = amp[POISE_AMP_ABDOMEN_X];
}

/* World frame of joint j from its parent's (already computed) frame. */
static void fk_joint(const poise_body *b, const poise_pose *pose, poise_fk *fk, int j) {
    if (j == POISE_PELVIS) {
        fk->joint[j].rot = pose->root_rot;
        fk->joint[j].pos = pose->root_pos;
        return;
    }
    const poise_xform *P = &fk->joint[poise_joint_parent(j)];
    fk->joint[j].pos = poise_v3_add(P->pos, poise_quat_rotate(P->rot, b->offset[j]));
    fk->joint[j].rot = poise_quat_mul(P->rot, poise_pose_joint_rotation(pose, j));
}

/* The spine up to the collars (what the arms and the reach penalty need). */
static void fk_upper(solver *s) {
    static const int chain[] = {POISE_PELVIS, POISE_ABDOMEN, POISE_CHEST, POISE_COLLAR_L,
                                POISE_COLLAR_R};
    for (size_t i = 0; i < sizeof chain / sizeof chain[0]; i++)
        fk_joint(s->body, &s->pose, &s->fk, chain[i]);
}

/* Full evaluation at the current amplitudes and the given balance offsets:
 * lower body -> torso -> arms -> head -> FK -> COM. */
static poise_vec3 eval_full(solver *s, const double offset[2]) {
    const poise_shape_params *p = s->p;
    s->offset[0] = offset[0], s->offset[1] = offset[1];
    s->lb.ankle_offset_x = offset[0];
    s->lb.ankle_offset_z = offset[1];
    /* No result record here (it costs a readback per call); fill_result gets it
     * once for the final offsets. */
    poise_lower_body_solve(s->body, &s->lb, &p->lower_body, &s->pose, NULL);
    poise_torso t;
    torso_from_amps(&p->torso, s->amp, &t);
    poise_torso_apply(&t, &s->pose);
    fk_upper(s);
    for (int side = 0; side < 2; side++) {
        const poise_xform *collar = &s->fk.joint[side ? POISE_COLLAR_R : POISE_COLLAR_L];
        if (p->reach[side].active)
            poise_arm_solve_target(s->body, side, collar, p->reach[side].target,
                                   p->arm[side].swivel, &s->pose, &s->arm[side]);
        else
            poise_arm_solve_free(s->body, side, collar, &p->arm[side], &s->pose, &s->arm[side]);
    }
    if (p->gaze_active)
        poise_head_look_at(s->body, &s->fk.joint[POISE_CHEST], p->gaze_point, p->head_weight,
                           &p->head, &s->pose, &s->head);
    poise_fk_compute(s->body, &s->pose, &s->fk);
    s->pose_evals++;
    return poise_body_com(s->body, &s->fk);
}

static int balance_cb(void *user, const double offset[2], poise_vec2 *com_xz, poise_error *err) {
    (void)err;
    solver *s = user;
    poise_vec3 c = eval_full(s, offset);
    s->balance_evals++;
    com_xz->x = c.x, com_xz->y = c.z;
    return 0;
}

/* Exact balance at the current amplitudes (warm from *bs). The last evaluation
 * is at the returned offsets, so s->pose is the balanced pose. (The look-at is
 * continuous in the chest frame, gaze points behind the head included, so the
 * COM is a continuous function of the offsets.) */
static int balance(solver *s, poise_balance_state *bs, poise_balance_result *br, poise_error *err) {
    return poise_balance_search(&s->p->balance_opt, s->target, balance_cb, s, bs, br, err);
}

static void shoulders(solver *s, const double *amp, poise_vec3 out[2]);

/* Objective: amplitude penalties, plus reach penalties on the shoulder-target
 * distances with the lower body (root frame and legs) held as last evaluated. */
static double objective(const double *amp, void *user) {
    solver *s = user;
    const poise_shape_params *p = s->p;
    s->obj_evals++;
    double f = 0;
    for (int i = 0; i < POISE_AMP_COUNT; i++)
        if (p->amp[i].weight > 0) f += p->amp[i].weight * poise_penalty_eval(&s->pen[i], amp[i]);
    if (!s->nreach) return f;
    poise_vec3 sh[2];
    shoulders(s, amp, sh);
    for (int side = 0; side < 2; side++) {
        if (!p->reach[side].active) continue;
        double d = poise_v3_dist(sh[side], p->reach[side].target);
        f += p->reach_term.weight * poise_penalty_eval(&s->reach_pen[side], d);
    }
    return f;
}

/* Shoulder positions for amplitudes amp with the lower body held as last
 * evaluated, plus (when predict is on) the first-order effect of re-balancing:
 * offsets move by K (amp - amp0) and the shoulders by S times that. */
static void shoulders(solver *s, const double *amp, poise_vec3 out[2]) {
    poise_torso t;
    torso_from_amps(&s->p->torso, amp, &t);
    poise_torso_apply(&t, &s->pose);
    fk_upper(s);
    double doff[2] = {0, 0};
    if (s->predict)
        for (int k = 0; k < 2; k++)
            for (int i = 0; i < POISE_AMP_COUNT; i++)
                doff[k] += s->K[k][i] * (amp[i] - s->amp0[i]);
    for (int side = 0; side < 2; side++) {
        poise_arm_reach(s->body, side, &s->fk.joint[side ? POISE_COLLAR_R : POISE_COLLAR_L],
                        poise_v3(0, 0, 0), &out[side], NULL, NULL);
        if (s->predict)
            out[side] = poise_v3_madd(poise_v3_madd(out[side], s->S[side][0], doff[0]),
                                      s->S[side][1], doff[1]);
    }
}

/* Sets up the balance prediction at the balanced pose of (s->amp, s->offset):
 * the COM's sensitivity to each amplitude (finite differences over full
 * evaluations), the balance Jacobian of the search, and the shoulders'
 * sensitivity to the offsets. Restores the held lower body afterwards. */
static void predict_setup(solver *s, const poise_balance_state *bs, const int *fixed) {
    s->predict = 0;
    if (!bs->J_valid) return;
    const double *J = bs->J;
    double det = J[0] * J[3] - J[1] * J[2];
    if (!(fabs(det) > 1e-12)) return;
    double Ji[4] = {J[3] / det, -J[1] / det, -J[2] / det, J[0] / det};
    double off0[2] = {s->offset[0], s->offset[1]};
    memcpy(s->amp0, s->amp, sizeof s->amp0);
    poise_vec3 c0 = eval_full(s, off0);
    const double h = 1e-4;
    for (int i = 0; i < POISE_AMP_COUNT; i++) {
        s->K[0][i] = s->K[1][i] = 0;
        if (fixed[i]) continue;
        s->amp[i] = s->amp0[i] + h;
        poise_vec3 c = eval_full(s, off0);
        s->amp[i] = s->amp0[i];
        double dcx = (c.x - c0.x) / h, dcz = (c.z - c0.z) / h;
        s->K[0][i] = -(Ji[0] * dcx + Ji[1] * dcz);
        s->K[1][i] = -(Ji[2] * dcx + Ji[3] * dcz);
    }
    poise_vec3 sh0[2], sh1[2];
    shoulders(s, s->amp0, sh0);
    for (int k = 0; k < 2; k++) {
        double off[2] = {off0[0], off0[1]};
        off[k] += h;
        s->lb.ankle_offset_x = off[0], s->lb.ankle_offset_z = off[1];
        poise_lower_body_solve(s->body, &s->lb, &s->p->lower_body, &s->pose, NULL);
        shoulders(s, s->amp0, sh1);
        for (int side = 0; side < 2; side++)
            s->S[side][k] = poise_v3_scale(poise_v3_sub(sh1[side], sh0[side]), 1.0 / h);
    }
    s->lb.ankle_offset_x = off0[0], s->lb.ankle_offset_z = off0[1];
    poise_lower_body_solve(s->body, &s->lb, &s->p->lower_body, &s->pose, NULL);
    s->offset[0] = off0[0], s->offset[1] = off0[1];
    s->predict = 1;
}

static double now_us(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

static void setup(solver *s, const poise_body *body, const poise_shape_params *p) {
    memset(s, 0, sizeof *s);
    s->body = body;
    s->p = p;
    s->lb.foot[0] = p->feet[0];
    s->lb.foot[1] = p->feet[1];
    s->lb.knee[0] = p->knee[0];
    s->lb.knee[1] = p->knee[1];
    s->lb.root = p->dominant;
    s->lb.pelvis_x = p->pelvis[0];
    s->lb.pelvis_y = p->pelvis[1];
    s->lb.pelvis_z = p->pelvis[2];
    poise_pose_rest(body, &s->pose);
    const double desired[POISE_AMP_COUNT] = {p->torso.sagittal,   p->torso.coronal,
                                             p->torso.transverse, p->torso.collar_y,
                                             p->torso.collar_z,   p->torso.abdomen_x};
    for (int i = 0; i < POISE_AMP_COUNT; i++) {
        const poise_amp_term *a = &p->amp[i];
        s->pen[i] = poise_penalty_make(desired[i], a->width, a->steepness, a->asymmetry);
        s->amp[i] = desired[i];
    }
    s->target = poise_balance_target_point(body, p->feet, p->dominant, &p->balance);
    for (int side = 0; side < 2; side++) {
        if (!p->reach[side].active) continue;
        s->nreach++;
        /* Reach of the arm: independent of the pose (bone lengths). */
        poise_xform id = poise_xform_identity();
        poise_arm_reach(body, side, &id, poise_v3(0, 0, 0), NULL, &s->max_reach[side], NULL);
        double L = s->max_reach[side];
        s->reach_pen[side] =
            poise_penalty_make(p->reach_term.fraction * L, 0.0, p->reach_term.steepness / L, 0.0);
        s->reach_pen[side].low_open = 1e300;
    }
}

static double exact_objective(solver *s) {
    double f = 0;
    for (int i = 0; i < POISE_AMP_COUNT; i++)
        if (s->p->amp[i].weight > 0)
            f += s->p->amp[i].weight * poise_penalty_eval(&s->pen[i], s->amp[i]);
    for (int side = 0; side < 2; side++)
        if (s->p->reach[side].active)
            f += s->p->reach_term.weight *
                 poise_penalty_eval(&s->reach_pen[side], s->arm[side].shoulder_target);
    return f;
}

static void fill_result(solver *s, poise_shape_result *r) {
    const poise_body *b = s->body;
    const poise_shape_params *p = s->p;
    r->pose = s->pose;
    memcpy(r->amp, s->amp, sizeof r->amp);
    r->com = poise_body_com(b, &s->fk);
    r->com_xz.x = r->com.x, r->com_xz.y = r->com.z;
    r->com_target_xz = s->target;
    r->com_error_m = hypot(r->com_xz.x - s->target.x, r->com_xz.y - s->target.y);
    int contact[2] = {1, 1};
    r->target_inside_support = poise_balance_support_distance(b, p->feet, contact, s->target) < 0;
    r->support_distance_m = poise_balance_support_distance(b, p->feet, contact, r->com_xz);
    r->inside_support = r->support_distance_m < 0;
    r->balance_converged = r->com_error_m <= p->balance_opt.tol * (1 + 1e-9);
    r->ankle_offset[0] = s->offset[0], r->ankle_offset[1] = s->offset[1];
    /* Feet: the ankle and every monitor point against the input frames. */
    double drift = 0;
    for (int side = 0; side < 2; side++) {
        const poise_xform *want = &p->feet[side];
        const poise_xform *got = &s->fk.joint[side ? POISE_ANKLE_R : POISE_ANKLE_L];
        drift = fmax(drift, poise_v3_dist(want->pos, got->pos));
        for (int m = 0; m < POISE_MON_PER_FOOT; m++)
            drift = fmax(drift, poise_v3_dist(poise_xform_apply(*want, b->monitor[side][m]),
                                              s->fk.monitor[side][m]));
    }
    r->feet_drift_m = drift;
    for (int side = 0; side < 2; side++) {
        r->reach[side].active = p->reach[side].active;
        r->reach[side].target = p->reach[side].target;
        r->reach[side].wrist = s->fk.joint[side ? POISE_WRIST_R : POISE_WRIST_L].pos;
        r->reach[side].shoulder_target_m = s->arm[side].shoulder_target;
        if (p->reach[side].active) {
            r->reach[side].error_m = poise_v3_dist(r->reach[side].wrist, p->reach[side].target);
            r->reach[side].reachable = s->arm[side].reachable;
            r->reach[side].max_reach_m = s->max_reach[side];
        } else {
            r->reach[side].error_m = 0;
            r->reach[side].reachable = 1;
            r->reach[side].max_reach_m = 0;
        }
    }
    r->gaze_active = p->gaze_active;
    r->head = s->head;
    r->gaze_error = 0;
    if (p->gaze_active) { /* achieved aim: head +Z vs the direction to the point */
        const poise_xform *h = &s->fk.joint[POISE_HEAD];
        poise_vec3 f = poise_quat_rotate(h->rot, poise_v3(0, 0, 1));
        poise_vec3 d = poise_v3_normalize(poise_v3_sub(p->gaze_point, h->pos));
        r->gaze_error = atan2(poise_v3_norm(poise_v3_cross(f, d)), poise_v3_dot(f, d));
    }
    {
        poise_pose scratch = s->pose; /* same offsets: the same lower body, with its record */
        s->lb.ankle_offset_x = s->offset[0], s->lb.ankle_offset_z = s->offset[1];
        poise_lower_body_solve(b, &s->lb, &p->lower_body, &scratch, &s->lbres);
        r->lower_body = s->lbres;
    }
    r->objective = exact_objective(s);
    int outside = 0;
    for (int d = 6; d < POISE_DOF_COUNT; d++) {
        double lo, hi, v = s->pose.angle[d - 6];
        poise_dof_limits(d, &lo, &hi);
        if (v < lo - 1e-9 || v > hi + 1e-9) outside++;
    }
    r->limits_exceeded = outside;
    r->pose_evals = s->pose_evals;
    r->objective_evals = s->obj_evals;
    r->balance_evals = s->balance_evals;
}

/* The shared body of solve and solve_step. */
static int solve(const poise_body *body, const poise_shape_params *p, poise_shape_state *state,
                 int sequence, poise_shape_result *res, poise_error *err) {
    double t0 = now_us();
    memset(res, 0, sizeof *res);
    if (poise_shape_params_check(body, p, err)) return -1;
    solver s;
    setup(&s, body, p);
    poise_shape_state local;
    if (!state) poise_shape_state_reset(&local), state = &local;
    if (!state->valid) poise_balance_state_reset(&state->balance);

    if (sequence) {
        /* Section 4 feedback: advance the offsets from the COM error of this
         * frame's pose at the controller's offsets, then land exactly below. */
        if (!state->ctrl_ready) {
            poise_pose rest;
            poise_fk fk;
            poise_pose_rest(body, &rest);
            poise_fk_compute(body, &rest, &fk);
            double h = poise_body_com(body, &fk).y - p->feet[p->dominant].pos.y;
            poise_balance_controller_init(&state->ctrl, &p->feet[p->dominant], h);
            state->ctrl.lo[0] = p->balance_opt.lo[0], state->ctrl.hi[0] = p->balance_opt.hi[0];
            state->ctrl.lo[1] = p->balance_opt.lo[1], state->ctrl.hi[1] = p->balance_opt.hi[1];
            if (state->valid) {
                state->ctrl.offset[0] = state->balance.offset[0];
                state->ctrl.offset[1] = state->balance.offset[1];
            }
            state->ctrl_ready = 1;
        }
        poise_vec3 c = eval_full(&s, state->ctrl.offset);
        poise_vec2 com = {c.x, c.z};
        double next[2];
        poise_balance_controller_step(&state->ctrl, s.target, com, next);
        state->balance.offset[0] = next[0], state->balance.offset[1] = next[1];
    }

    poise_balance_result br;
    poise_optimizer_result orr = {0, 0, 0, POISE_OPT_ZERO};
    double lo[POISE_AMP_COUNT], hi[POISE_AMP_COUNT], step[POISE_AMP_COUNT];
    int fixed[POISE_AMP_COUNT];
    for (int i = 0; i < POISE_AMP_COUNT; i++) {
        lo[i] = p->amp[i].lo, hi[i] = p->amp[i].hi;
        fixed[i] = p->amp[i].fixed;
    }
    /* A straight class has all-zero weights: its amplitude moves nothing, so
     * searching it would only spend evaluations. */
    if (p->torso.sagittal_class == POISE_SPINE_STRAIGHT) fixed[POISE_AMP_SAGITTAL] = 1;
    if (p->torso.coronal_class == POISE_SPINE_STRAIGHT) fixed[POISE_AMP_CORONAL] = 1;
    for (int i = 0; i < POISE_AMP_COUNT; i++) {
        step[i] = 0.05 * (hi[i] - lo[i]) / 2; /* 5% of the half range */
    }
    int status = 0;
    poise_error berr;
    if (!s.nreach) {
        /* No world constraint: the desired amplitudes are the optimum (the
         * optimizer confirms it in one evaluation), then balance once. */
        if (poise_optimize(objective, &s, POISE_AMP_COUNT, s.amp, lo, hi, step, fixed, &p->opt,
                           &orr, err))
            return -1;
        res->iterations = orr.iterations;
        status = balance(&s, &state->balance, &br, &berr);
    } else {
        if (state->valid) /* warm start: the last solution's amplitudes */
            for (int i = 0; i < POISE_AMP_COUNT; i++)
                if (!fixed[i]) s.amp[i] = fmin(hi[i], fmax(lo[i], state->amp[i]));
        status = balance(&s, &state->balance, &br, &berr);
        for (int round = 0; round < p->max_rounds; round++) {
            res->rounds++;
            predict_setup(&s, &state->balance, fixed);
            if (poise_optimize(objective, &s, POISE_AMP_COUNT, s.amp, lo, hi, step, fixed, &p->opt,
                               &orr, err))
                return -1;
            res->iterations += orr.iterations;
            poise_vec3 held[2];
            shoulders(&s, s.amp, held);
            status = balance(&s, &state->balance, &br, &berr);
            /* The balanced pose is the last evaluated one; its shoulders: */
            double moved = fmax(poise_v3_dist(held[0], s.arm[0].shoulder),
                                poise_v3_dist(held[1], s.arm[1].shoulder));
            if (moved <= p->reach_shoulder_tol) break;
        }
        s.predict = 0;
    }
    res->stop = orr.stop;
    fill_result(&s, res);
    state->valid = 1;
    memcpy(state->amp, s.amp, sizeof s.amp);
    if (sequence) {
        state->ctrl.offset[0] = state->balance.offset[0];
        state->ctrl.offset[1] = state->balance.offset[1];
    }
    res->solve_us = now_us() - t0;
    if (status) {
        if (err) *err = berr;
        return -1;
    }
    return 0;
}

int poise_shape_solve(const poise_body *body, const poise_shape_params *p, poise_shape_state *state,
                      poise_shape_result *res, poise_error *err) {
    return solve(body, p, state, 0, res, err);
}

int poise_shape_solve_step(const poise_body *body, const poise_shape_params *p,
                           poise_shape_state *state, poise_shape_result *res, poise_error *err) {
    return solve(body, p, state, 1, res, err);
}
