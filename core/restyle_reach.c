/* Reach with torso help (restyle): the shape solver's optimisation (paper
 * section 5.2, poise/shape_solver.h) over torso amplitude offsets added to the
 * composed pose of a frame. Objective = the amplitude penalties around 0 (the
 * shape solver's default penalty shapes, weights and bounds) + one reach
 * penalty per reaching wrist on its shoulder-target distance (desired: the
 * shape solver's fraction of the arm's full reach, free when closer). A target
 * the arm reaches alone costs nothing at zero bend, so the torso bends only as
 * far as a reach needs. See restyle_internal.h. */
#include <math.h>
#include <string.h>

#include "poise/arms.h"
#include "poise/shape_solver.h"
#include "poise/torso.h"
#include "restyle_internal.h"

void rs_torso_help_init(const poise_body *b, rs_torso_help *h) {
    memset(h, 0, sizeof *h);
    poise_shape_params sp;
    poise_shape_params_default(b, &sp);
    /* The DOF offsets of a unit amplitude: Large C in both spine planes (the
     * whole spine bends toward the target), collars aligned. Linear in the
     * amplitudes (poise_torso_apply writes weight x amplitude). */
    for (int a = 0; a < POISE_AMP_COUNT; a++) {
        poise_torso t;
        memset(&t, 0, sizeof t);
        t.sagittal_class = t.coronal_class = POISE_SPINE_LARGE_C;
        t.collar_y_state = t.collar_z_state = POISE_COLLAR_ALIGNED;
        double *amp[POISE_AMP_COUNT] = {&t.sagittal, &t.coronal,  &t.transverse,
                                        &t.collar_y, &t.collar_z, &t.abdomen_x};
        *amp[a] = 1;
        poise_pose zero;
        memset(&zero, 0, sizeof zero);
        poise_torso_apply(&t, &zero);
        memcpy(h->basis[a], zero.angle, sizeof h->basis[a]);
        const poise_amp_term *T = &sp.amp[a];
        h->amp_weight[a] = T->weight;
        /* No basin (the shape solver's default is 0.1 rad nearly free): in a
         * basin many bends reach the target equally well, the minimiser wanders
         * from frame to frame and each wander is a jerk. Without one the bend is
         * the unique least-penalised one and follows the target smoothly. */
        h->amp_pen[a] = poise_penalty_make(0, 0, T->steepness, T->asymmetry);
        h->lo[a] = T->lo, h->hi[a] = T->hi;
        h->fixed[a] = T->fixed;
    }
    for (int i = 0; i < POISE_ANGLE_COUNT; i++) {
        int moves = 0;
        for (int a = 0; a < POISE_AMP_COUNT; a++)
            moves |= h->basis[a][i] != 0;
        if (moves) h->dof[h->ndof++] = i;
    }
    h->reach_weight = sp.reach_term.weight;
    poise_xform id = poise_xform_identity();
    for (int s = 0; s < 2; s++) {
        poise_arm_reach(b, s, &id, poise_v3(0, 0, 0), NULL, &h->max_reach[s], NULL);
        double L = h->max_reach[s];
        h->reach_pen[s] =
            poise_penalty_make(sp.reach_term.fraction * L, 0, sp.reach_term.steepness / L, 0);
        h->reach_pen[s].low_open = 1e300;
    }
    poise_optimizer_options_default(&h->opt);
    /* Tighter than the shape solver's early stops (rel_tol 0.2, zero_tol 1e-3):
     * frame after frame the bend must follow the target continuously, and an
     * early stop leaves a step each time the stopping point moves (rel_tol 1e-3
     * gave pops on guide_normal; 1e-4 none, at ~420 evaluations per frame). The
     * small first step suits the warm start from the previous frame's bend. */
    h->opt.zero_tol = 1e-14;
    h->opt.rel_tol = 1e-4;
    h->opt.abs_tol = 1e-13;
    h->opt.line_tol = 1e-5;
    h->opt.initial_step = 0.005;
    h->opt.pattern_move = 1;
    h->opt.powell = 1;
}

void rs_torso_apply_amp(const rs_torso_help *h, const double *upper0, const double *amp,
                        poise_pose *pose) {
    /* Angles no amplitude moves are upper0's already (callers start from it). */
    for (int k = 0; k < h->ndof; k++) {
        int i = h->dof[k];
        double v = upper0[i];
        for (int a = 0; a < POISE_AMP_COUNT; a++)
            v += amp[a] * h->basis[a][i];
        pose->angle[i] = v;
    }
}

/* World frame of joint j from its parent's frame P. */
static poise_xform child_frame(const poise_body *b, const poise_pose *pose, const poise_xform *P,
                               int j) {
    poise_xform X;
    X.pos = poise_v3_add(P->pos, poise_quat_rotate(P->rot, b->offset[j]));
    X.rot = poise_quat_mul(P->rot, poise_pose_joint_rotation(pose, j));
    return X;
}

double rs_reach_free_distance(const rs_reach_problem *p, int r) {
    int side = p->side[r];
    double fR = p->help->reach_pen[side].desired;
    /* Shoulder and composed wrist are both in the collar frame: their distance
     * does not depend on the torso. */
    double d0 = poise_v3_dist(p->wrist_local[r],
                              p->body->offset[side ? POISE_SHOULDER_R : POISE_SHOULDER_L]);
    double w = p->weight[r];
    return fmax(fR, (1 - w) * d0 + w * fR);
}

void rs_reach_hold(rs_reach_problem *p, const poise_pose *pose) {
    p->work = *pose;
    p->cached = 0;
    for (int r = 0; r < p->nreach; r++) {
        p->reach_pen[r] = p->help->reach_pen[p->side[r]];
        p->reach_pen[r].desired = rs_reach_free_distance(p, r);
    }
}

/* Brings the cache to amp: torso DOFs, chest frame, collar rotations and the
 * amplitude penalties, recomputing only what the changed amplitudes move. */
static void update(rs_reach_problem *p, const double *amp) {
    const rs_torso_help *h = p->help;
    int spine = !p->cached, collar = !p->cached;
    for (int a = 0; a < POISE_AMP_COUNT; a++) {
        if (p->cached && amp[a] == p->amp[a]) continue;
        if (a == POISE_AMP_COLLAR_Y || a == POISE_AMP_COLLAR_Z)
            collar = 1;
        else
            spine = 1;
        p->pen[a] = h->amp_weight[a] > 0
                        ? h->amp_weight[a] * poise_penalty_eval(&h->amp_pen[a], amp[a])
                        : 0;
        p->amp[a] = amp[a];
    }
    if (!spine && !collar) return;
    rs_torso_apply_amp(h, p->upper0, amp, &p->work);
    if (spine) {
        poise_xform P = {p->work.root_rot, p->work.root_pos};
        poise_xform A = child_frame(p->body, &p->work, &P, POISE_ABDOMEN);
        p->chest = child_frame(p->body, &p->work, &A, POISE_CHEST);
    }
    if (collar)
        for (int s = 0; s < 2; s++)
            p->collar_rot[s] =
                poise_pose_joint_rotation(&p->work, s ? POISE_COLLAR_R : POISE_COLLAR_L);
    p->cached = 1;
}

void rs_reach_chain(rs_reach_problem *p, const double *amp, poise_vec3 shoulder[],
                    poise_vec3 target[]) {
    update(p, amp);
    for (int r = 0; r < p->nreach; r++) {
        int side = p->side[r], k = side ? POISE_COLLAR_R : POISE_COLLAR_L;
        poise_xform K;
        K.pos = poise_v3_add(p->chest.pos, poise_quat_rotate(p->chest.rot, p->body->offset[k]));
        K.rot = poise_quat_mul(p->chest.rot, p->collar_rot[side]);
        shoulder[r] =
            poise_xform_apply(K, p->body->offset[side ? POISE_SHOULDER_R : POISE_SHOULDER_L]);
        /* The wrist target slides from where the composed arm puts the wrist (in
         * this torso) to the target, as in the final arm solve. */
        poise_vec3 w0 = poise_xform_apply(K, p->wrist_local[r]);
        target[r] = poise_v3_lerp(w0, p->target[r], p->weight[r]);
    }
}

double rs_reach_objective(const double *amp, void *user) {
    rs_reach_problem *p = user;
    const rs_torso_help *h = p->help;
    p->evals++;
    poise_vec3 sh[RS_MAX_REACH], t[RS_MAX_REACH];
    rs_reach_chain(p, amp, sh, t);
    double f = 0;
    for (int a = 0; a < POISE_AMP_COUNT; a++)
        f += p->pen[a];
    for (int r = 0; r < p->nreach; r++)
        f += h->reach_weight * poise_penalty_eval(&p->reach_pen[r], poise_v3_dist(sh[r], t[r]));
    return f;
}

int rs_reach_optimize(rs_reach_problem *p, double *amp) {
    const rs_torso_help *h = p->help;
    double zero[POISE_AMP_COUNT] = {0};
    /* The objective is >= 0 and 0 at no bend when every target is within the
     * reach penalty's free range: then no bend is the answer. */
    if (rs_reach_objective(zero, p) == 0) {
        memcpy(amp, zero, sizeof zero);
        return 0;
    }
    poise_optimizer_result res;
    int rc = poise_optimize(rs_reach_objective, p, POISE_AMP_COUNT, amp, h->lo, h->hi, NULL,
                            h->fixed, &h->opt, &res, NULL);
    p->iterations += res.iterations;
    return rc;
}
