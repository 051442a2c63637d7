/* Restyle: per-frame layering of shape-set offsets, balance shifts, reach and
 * gaze onto a fitted clip (poise/restyle.h, docs/restyle.md). */
#define _POSIX_C_SOURCE 199309L
#include "poise/restyle.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "poise/arms.h"
#include "poise/torso.h"
#include "restyle_internal.h"

void poise_edit_init(poise_edit *e) {
    memset(e, 0, sizeof *e);
    e->exaggerate = 1;
}

void poise_restyle_options_default(poise_restyle_options *opt) {
    memset(opt, 0, sizeof *opt);
    poise_contact_options_default(&opt->contacts);
    poise_balance_options_default(&opt->balance);
    opt->balance.tol = 1e-5;
    poise_lower_body_options_default(&opt->lower_body);
    poise_head_options_default(&opt->head);
    opt->planted_tradeoff = 1;
    opt->reach_torso = 1;
    opt->force_solve = 0;
    opt->pop_factor = 2;
    opt->pop_floor = 10;
}

void poise_restyle_result_free(poise_restyle_result *r) {
    if (!r) return;
    free(r->poses);
    free(r->touched);
    free(r->blending);
    free(r->com_target);
    free(r->com);
    free(r->target_inside);
    free(r->reach_error);
    poise_contacts_free(&r->contacts);
    memset(r, 0, sizeof *r);
}

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* out[f] = the Hann-weighted mean of flag[g * stride] over |g - f| <= half. */
static void hann_mean(const unsigned char *flag, int stride, int n, int half, double *out,
                      int out_stride) {
    for (int f = 0; f < n; f++) {
        double k = 0, on = 0;
        for (int g = f - half; g <= f + half; g++) {
            if (g < 0 || g >= n) continue;
            double w = 0.5 + 0.5 * cos(POISE_PI * (g - f) / (half + 1.0));
            k += w, on += w * flag[(size_t)g * stride];
        }
        out[(size_t)f * out_stride] = k > 0 ? on / k : 0;
    }
}

static int contact_half(double frame_time) {
    int half = (int)lround(RS_CONTACT_HALF_S / frame_time);
    return half < 2 ? 2 : half;
}

void rs_contact_weights(const poise_contacts *ct, double frame_time, double *w) {
    for (int s = 0; s < 2; s++)
        hann_mean(ct->planted + s, 2, ct->nframes, contact_half(frame_time), w + s, 2);
}

void rs_support_weights(const poise_contacts *ct, double frame_time, double *w) {
    /* support[] holds POISE_LEFT (0) / POISE_RIGHT (1): its mean is the right's weight. */
    hann_mean(ct->support, 1, ct->nframes, contact_half(frame_time), w, 1);
}

/* ---- points ---- */

poise_vec3 rs_point(const poise_point *p, const poise_fk *base_fk, int frame) {
    poise_vec3 x;
    switch (p->kind) {
    case POISE_POINT_JOINT:
        x = p->target < POISE_JOINT_COUNT ? base_fk->joint[p->target].pos
                                          : base_fk->end[p->target - POISE_JOINT_COUNT];
        break;
    case POISE_POINT_TRACK:
        x = p->track[frame];
        break;
    case POISE_POINT_FIXED:
    default:
        x = p->fixed;
        break;
    }
    return poise_v3_add(x, p->offset);
}

static int check_point(const poise_point *p, const char *what, poise_error *err) {
    switch (p->kind) {
    case POISE_POINT_FIXED:
        if (!isfinite(p->fixed.x) || !isfinite(p->fixed.y) || !isfinite(p->fixed.z))
            return poise_error_set(err, "%s: point not finite", what);
        break;
    case POISE_POINT_JOINT:
        if (p->target < 0 || p->target >= POISE_JOINT_COUNT + POISE_END_COUNT)
            return poise_error_set(err, "%s: joint %d does not exist", what, p->target);
        break;
    case POISE_POINT_TRACK:
        if (!p->track) return poise_error_set(err, "%s: no track points", what);
        break;
    default:
        return poise_error_set(err, "%s: unknown point kind", what);
    }
    if (!isfinite(p->offset.x) || !isfinite(p->offset.y) || !isfinite(p->offset.z))
        return poise_error_set(err, "%s: offset not finite", what);
    return 0;
}

static int check_window(const poise_window *w, const char *what, poise_error *err) {
    if (!isfinite(w->first) || !isfinite(w->last) || !(w->last >= w->first))
        return poise_error_set(err, "%s: frame range [%g, %g] is empty or not finite", what,
                               w->first, w->last);
    if (!(w->blend_in >= 0) || !(w->blend_out >= 0) || !isfinite(w->blend_in) ||
        !isfinite(w->blend_out))
        return poise_error_set(err, "%s: blends must be >= 0", what);
    if ((int)w->ease < 0 || w->ease > POISE_EASE_HOLD)
        return poise_error_set(err, "%s: unknown ease", what);
    return 0;
}

int rs_edit_check(const poise_edit *e, poise_error *err) {
    char what[160];
    if (e->nlayers < 0 || e->nlayers > POISE_EDIT_MAX_LAYERS || e->nreach < 0 ||
        e->nreach > POISE_EDIT_MAX_REACH || e->ngaze < 0 || e->ngaze > POISE_EDIT_MAX_GAZE)
        return poise_error_set(err, "edit: too many layers, reaches or gazes");
    for (int l = 0; l < e->nlayers; l++) {
        const poise_layer *L = &e->layer[l];
        snprintf(what, sizeof what, "layer %d (%s)", l + 1,
                 L->kind == POISE_LAYER_SET ? L->set.name : "parameters");
        if (poise_curve_check(&L->intensity, err)) return poise_error_prefix(err, "%s", what);
        if (L->kind == POISE_LAYER_SET) {
            for (int k = 0; k < L->intensity.nkeys; k++) {
                double v = L->intensity.key[k].value;
                if (v < L->set.min_intensity - 1e-12 || v > L->set.max_intensity + 1e-12)
                    return poise_error_set(err, "%s: intensity %g at key %d outside [%g, %g]", what,
                                           v, k + 1, L->set.min_intensity, L->set.max_intensity);
            }
        } else if (L->kind == POISE_LAYER_PARAMS) {
            for (int p = 0; p < POISE_SHAPE_DIM; p++)
                if (!isfinite(L->params.v[p]))
                    return poise_error_set(err, "%s: %s not finite", what,
                                           poise_shape_param_name(p));
        } else
            return poise_error_set(err, "%s: unknown layer kind", what);
        if (L->has_object && check_point(&L->object, what, err)) return -1;
    }
    for (int r = 0; r < e->nreach; r++) {
        const poise_reach_edit *R = &e->reach[r];
        snprintf(what, sizeof what, "reach %d", r + 1);
        if (R->side != POISE_LEFT && R->side != POISE_RIGHT)
            return poise_error_set(err, "%s: side must be left or right", what);
        if (check_point(&R->target, what, err) || check_window(&R->window, what, err)) return -1;
        if (!isfinite(R->swivel)) return poise_error_set(err, "%s: swivel not finite", what);
    }
    for (int g = 0; g < e->ngaze; g++) {
        const poise_gaze_edit *G = &e->gaze[g];
        snprintf(what, sizeof what, "gaze %d", g + 1);
        if (check_point(&G->target, what, err) || check_window(&G->window, what, err)) return -1;
        if (!(G->weight >= 0 && G->weight <= 1))
            return poise_error_set(err, "%s: weight %g outside [0, 1]", what, G->weight);
    }
    if (!(e->exaggerate > -10 && e->exaggerate < 10))
        return poise_error_set(err, "exaggerate: K = %g outside (-10, 10)", e->exaggerate);
    return 0;
}

/* ---- frame composition ---- */

/* Heading frame of a pose: pelvis +Z projected on the floor (Z), X = Y x Z. */
void rs_heading(const poise_pose *pose, poise_vec3 *ex, poise_vec3 *ez) {
    poise_vec3 z = poise_quat_rotate(pose->root_rot, poise_v3(0, 0, 1));
    z.y = 0;
    double n = poise_v3_norm(z);
    *ez = n > 1e-9 ? poise_v3_scale(z, 1 / n) : poise_v3(0, 0, 1);
    *ex = poise_v3(ez->z, 0, -ez->x);
}

/* Adds a shape vector's torso amplitudes (through its states) to a DOF delta. */
static void add_torso(const poise_shape_vector *vec, double *dang) {
    poise_torso t;
    memset(&t, 0, sizeof t);
    const int *st = vec->states;
    t.sagittal_class = st[POISE_ST_SAGITTAL_CLASS] >= 0
                           ? (poise_spine_class)st[POISE_ST_SAGITTAL_CLASS]
                           : POISE_SPINE_LARGE_C;
    t.coronal_class = st[POISE_ST_CORONAL_CLASS] >= 0
                          ? (poise_spine_class)st[POISE_ST_CORONAL_CLASS]
                          : POISE_SPINE_LARGE_C;
    t.collar_y_state = st[POISE_ST_COLLAR_Y] >= 0 ? (poise_collar_state)st[POISE_ST_COLLAR_Y]
                                                  : POISE_COLLAR_ALIGNED;
    t.collar_z_state = st[POISE_ST_COLLAR_Z] >= 0 ? (poise_collar_state)st[POISE_ST_COLLAR_Z]
                                                  : POISE_COLLAR_ALIGNED;
    const double *v = vec->v;
    t.sagittal = v[POISE_SP_SAGITTAL];
    t.coronal = v[POISE_SP_CORONAL];
    t.transverse = v[POISE_SP_TRANSVERSE];
    t.abdomen_x = v[POISE_SP_ABDOMEN_X];
    t.collar_y = v[POISE_SP_COLLAR_Y];
    t.collar_z = v[POISE_SP_COLLAR_Z];
    poise_pose zero;
    memset(&zero, 0, sizeof zero);
    poise_torso_apply(&t, &zero);
    for (int i = 0; i < POISE_ANGLE_COUNT; i++)
        dang[i] += zero.angle[i];
}

/* World (x, z) shift of the COM target for a (du, dv) move in the feet frame
 * of poise/balance.h, from where the captured COM is. u runs from the root foot
 * to the other, so the move depends on the root: the set's dominant foot when it
 * names one, else the support foot - blended by the smoothed support weight, so
 * the target does not jump when the support switches. */
static poise_vec2 feet_shift(const rs_ctx *c, int f, const poise_fk *base_fk, int dominant,
                             double du, double dv) {
    poise_xform feet[2] = {base_fk->joint[POISE_ANKLE_L], base_fk->joint[POISE_ANKLE_R]};
    double wr = c->support_w[f]; /* weight of the right foot as root */
    if (dominant == POISE_LEFT || dominant == POISE_RIGHT) wr = dominant == POISE_RIGHT;
    poise_vec2 d = {0, 0};
    for (int root = 0; root < 2; root++) {
        double w = root == POISE_RIGHT ? wr : 1 - wr, u, v;
        if (w == 0 || poise_balance_uv(c->body, feet, root, c->base_com[f], &u, &v)) continue;
        poise_vec2 p0 = poise_balance_point(c->body, feet, root, u, v);
        poise_vec2 p1 = poise_balance_point(c->body, feet, root, u + du, v + dv);
        d.x += w * (p1.x - p0.x), d.y += w * (p1.y - p0.y);
    }
    return d;
}

/* Adds the rest of a shape vector (lower body, balance, arms, gaze) to fe. */
static void add_vector(const rs_ctx *c, int f, const poise_fk *base_fk,
                       const poise_shape_vector *vec, rs_frame *fe) {
    const double *v = vec->v;
    add_torso(vec, fe->dang);
    fe->pelvis[0] += v[POISE_SP_PELVIS_X];
    fe->pelvis[1] += v[POISE_SP_PELVIS_Y];
    fe->pelvis[2] += v[POISE_SP_PELVIS_Z];
    fe->knee[0] += v[POISE_SP_KNEE_L];
    fe->knee[1] += v[POISE_SP_KNEE_R];
    if (v[POISE_SP_BALANCE_U] != 0 || v[POISE_SP_BALANCE_V] != 0) {
        poise_vec2 d = feet_shift(c, f, base_fk, vec->states[POISE_ST_DOMINANT],
                                  v[POISE_SP_BALANCE_U], v[POISE_SP_BALANCE_V]);
        fe->shift.x += d.x, fe->shift.y += d.y;
    }
    poise_vec3 ex, ez;
    rs_heading(&c->base[f], &ex, &ez);
    poise_vec3 sh = poise_v3_add(poise_v3_scale(ex, v[POISE_SP_SHIFT_X]),
                                 poise_v3_scale(ez, v[POISE_SP_SHIFT_Z]));
    fe->shift.x += sh.x, fe->shift.y += sh.z;
    /* Free-arm offsets (poise/arms.h conventions: shoulder Z = out, mirrored on the
     * right; shoulder X = -forward; elbow X = -bend). */
    fe->dang[POISE_DOF_SHOULDER_L_Z - 6] += v[POISE_SP_ARM_OUT_L];
    fe->dang[POISE_DOF_SHOULDER_R_Z - 6] -= v[POISE_SP_ARM_OUT_R];
    fe->dang[POISE_DOF_SHOULDER_L_X - 6] -= v[POISE_SP_ARM_FORWARD_L];
    fe->dang[POISE_DOF_SHOULDER_R_X - 6] -= v[POISE_SP_ARM_FORWARD_R];
    fe->dang[POISE_DOF_ELBOW_L_X - 6] -= v[POISE_SP_ELBOW_L];
    fe->dang[POISE_DOF_ELBOW_R_X - 6] -= v[POISE_SP_ELBOW_R];
    fe->swivel[0] += v[POISE_SP_SWIVEL_L];
    fe->swivel[1] += v[POISE_SP_SWIVEL_R];
    if (vec->states[POISE_ST_GAZE_OBJECT] == 1 && vec->has_object && fe->ngaze < RS_MAX_GAZE) {
        double w = v[POISE_SP_HEAD_WEIGHT];
        w = w < 0 ? 0 : w > 1 ? 1 : w;
        if (w > 0) {
            fe->gaze[fe->ngaze].point = vec->object;
            fe->gaze[fe->ngaze].weight = w;
            fe->ngaze++;
        }
    }
}

/* Everything the edit asks of frame f. */
static int build_frame(const rs_ctx *c, int f, const poise_fk *base_fk, rs_frame *fe,
                       poise_error *err) {
    const poise_edit *e = c->edit;
    memset(fe, 0, sizeof *fe);
    /* The stance the sets see (poise_shape_set_eval measures object directions
     * and places default objects in the frame of the feet): the captured ankles'
     * midpoint, but the heading frame's X instead of the ankle line, which
     * swings by tens of degrees with each step of a walk and would swing every
     * object-dependent parameter and default object with it. */
    poise_xform feet[2];
    {
        poise_vec3 ex, ez;
        rs_heading(&c->base[f], &ex, &ez);
        poise_vec3 mid = poise_v3_lerp(base_fk->joint[POISE_ANKLE_L].pos,
                                       base_fk->joint[POISE_ANKLE_R].pos, 0.5);
        feet[0] = base_fk->joint[POISE_ANKLE_L], feet[1] = base_fk->joint[POISE_ANKLE_R];
        feet[0].pos = poise_v3_madd(mid, ex, 0.1);
        feet[1].pos = poise_v3_madd(mid, ex, -0.1);
    }
    for (int l = 0; l < e->nlayers; l++) {
        const poise_layer *L = &e->layer[l];
        double i = poise_curve_eval(&L->intensity, f);
        if (i == 0) continue;
        poise_shape_vector vec;
        if (L->kind == POISE_LAYER_SET) {
            poise_vec3 obj;
            if (L->has_object) obj = rs_point(&L->object, base_fk, f);
            if (poise_shape_set_eval(&L->set, i, L->has_object ? &obj : NULL, feet, &vec, err))
                return poise_error_prefix(err, "frame %d: layer %d (%s)", f, l + 1, L->set.name);
        } else {
            vec = L->params;
            for (int p = 0; p < POISE_SHAPE_DIM; p++)
                vec.v[p] *= i;
            if (L->has_object) {
                vec.has_object = 1;
                vec.object = rs_point(&L->object, base_fk, f);
            }
        }
        add_vector(c, f, base_fk, &vec, fe);
        fe->active = 1;
    }
    if (c->readback) {
        double k1 = e->exaggerate - 1;
        const rs_readback *rb = &c->readback[f];
        for (int i = 0; i < POISE_ANGLE_COUNT; i++)
            fe->dang[i] += k1 * rb->dang[i];
        fe->pelvis[0] += k1 * rb->pelvis[0];
        fe->pelvis[2] += k1 * rb->pelvis[2];
        fe->knee[0] += k1 * rb->knee[0];
        fe->knee[1] += k1 * rb->knee[1];
        fe->shift.x += k1 * rb->com_shift.x;
        fe->shift.y += k1 * rb->com_shift.y;
        fe->swivel[0] += k1 * rb->swivel[0];
        fe->swivel[1] += k1 * rb->swivel[1];
        fe->active = 1;
    }
    for (int r = 0; r < e->nreach; r++) {
        const poise_reach_edit *R = &e->reach[r];
        double w = poise_window_weight(&R->window, f);
        if (!(w > 0) || fe->nreach >= RS_MAX_REACH) continue;
        rs_reach *x = &fe->reach[fe->nreach++];
        x->side = R->side;
        x->target = rs_point(&R->target, base_fk, f);
        x->weight = w;
        x->swivel = w * R->swivel;
        fe->active = 1;
    }
    for (int g = 0; g < e->ngaze; g++) {
        const poise_gaze_edit *G = &e->gaze[g];
        double w = poise_window_weight(&G->window, f) * G->weight;
        if (!(w > 0) || fe->ngaze >= RS_MAX_GAZE) continue;
        fe->gaze[fe->ngaze].point = rs_point(&G->target, base_fk, f);
        fe->gaze[fe->ngaze].weight = w;
        fe->ngaze++;
        fe->active = 1;
    }
    return 0;
}

/* Wrist position in the collar frame and the elbow swivel of the arm of a pose
 * (poise/arms.h's swivel: 0 = the natural elbow-down plane). */
void rs_arm_local(const poise_body *b, const poise_pose *pose, int side, poise_vec3 *wrist,
                  double *swivel) {
    int sh = side ? POISE_SHOULDER_R : POISE_SHOULDER_L;
    poise_xform id = poise_xform_identity();
    /* Chain in the collar frame. */
    poise_xform S = {poise_pose_joint_rotation(pose, sh), b->offset[sh]};
    poise_xform E = poise_xform_mul(
        S, (poise_xform){poise_pose_joint_rotation(pose, sh + 1), b->offset[sh + 1]});
    poise_vec3 W = poise_xform_apply(E, b->offset[sh + 2]);
    *wrist = W;
    if (!swivel) return;
    poise_pose tmp = *pose;
    poise_arm_result ar;
    poise_arm_solve_target(b, side, &id, W, 0.0, &tmp, &ar);
    poise_vec3 a = poise_v3_sub(W, S.pos);
    double an = poise_v3_norm(a);
    if (an < 1e-9) {
        *swivel = 0;
        return;
    }
    a = poise_v3_scale(a, 1 / an);
    poise_vec3 e0 = poise_v3_sub(ar.elbow, S.pos), e1 = poise_v3_sub(E.pos, S.pos);
    e0 = poise_v3_madd(e0, a, -poise_v3_dot(e0, a));
    e1 = poise_v3_madd(e1, a, -poise_v3_dot(e1, a));
    double s = atan2(poise_v3_dot(a, poise_v3_cross(e0, e1)), poise_v3_dot(e0, e1));
    *swivel = side ? -s : s;
}

/* Turns an arm about its shoulder-wrist axis by swivel (positive lifts the elbow
 * away from the chest on both sides). Local: the collar frame. */
static void swivel_arm(const poise_body *b, poise_pose *pose, int side, double swivel) {
    int sh = side ? POISE_SHOULDER_R : POISE_SHOULDER_L;
    poise_vec3 W;
    rs_arm_local(b, pose, side, &W, NULL);
    poise_vec3 a = poise_v3_sub(W, b->offset[sh]);
    double an = poise_v3_norm(a);
    if (an < 1e-9) return;
    poise_quat q = poise_quat_axis_angle(poise_v3_scale(a, 1 / an), side ? -swivel : swivel);
    poise_pose_set_joint_rotation(pose, sh, poise_quat_mul(q, poise_pose_joint_rotation(pose, sh)));
}

typedef struct eval_ctx {
    const rs_ctx *c;
    const rs_frame *fe;
    poise_lb_input lb;
    poise_lb_options lbo; /* the trade-off of this frame and root */
    poise_pose upper;     /* composed upper body (torso, arms, head DOFs) */
    poise_pose pose;      /* last evaluated pose */
    poise_fk fk;
    poise_vec3 wrist_local[RS_MAX_REACH];
    double swivel0[RS_MAX_REACH];
    double reach_err[2];
    int evals;
} eval_ctx;

static poise_vec3 evaluate(eval_ctx *x, const double offset[2]) {
    const rs_ctx *c = x->c;
    const rs_frame *fe = x->fe;
    x->pose = x->upper;
    x->lb.ankle_offset_x = offset[0];
    x->lb.ankle_offset_z = offset[1];
    poise_lower_body_solve(c->body, &x->lb, &x->lbo, &x->pose, NULL);
    poise_fk_compute(c->body, &x->pose, &x->fk);
    if (fe->nreach || fe->ngaze) {
        for (int r = 0; r < fe->nreach; r++) {
            const rs_reach *R = &fe->reach[r];
            const poise_xform *collar = &x->fk.joint[R->side ? POISE_COLLAR_R : POISE_COLLAR_L];
            poise_vec3 w0 = poise_xform_apply(*collar, x->wrist_local[r]);
            poise_vec3 t = poise_v3_lerp(w0, R->target, R->weight);
            poise_arm_solve_target(c->body, R->side, collar, t, x->swivel0[r] + R->swivel, &x->pose,
                                   NULL);
        }
        for (int g = 0; g < fe->ngaze; g++) {
            /* The neck's parent frame is the chest's. */
            poise_head_look_at(c->body, &x->fk.joint[POISE_CHEST], fe->gaze[g].point,
                               fe->gaze[g].weight, &c->opt.head, &x->pose, NULL);
        }
        poise_fk_compute(c->body, &x->pose, &x->fk);
    }
    x->evals++;
    return poise_body_com(c->body, &x->fk);
}

static int balance_cb(void *user, const double offset[2], poise_vec2 *com, poise_error *err) {
    (void)err;
    poise_vec3 p = evaluate(user, offset);
    com->x = p.x, com->y = p.z;
    return 0;
}

/* One solve of frame f with the given root foot: the composed upper body, the
 * lower body read back from `from` (the base pose, or a blend of two solutions
 * when crossing a support switch) plus the frame's offsets (only when from is
 * the base), balanced on the target. */
typedef struct frame_out {
    poise_pose pose;
    poise_vec2 target, com;
    int failed, evals;
    double reach_err[2];
    double gaze_err;
    int has_gaze_err;
    int reach_rounds, reach_evals; /* torso help: optimizer iterations, objective evals */
} frame_out;

static void solve_root(const rs_ctx *c, int f, const rs_frame *fe, int root, const poise_pose *from,
                       rs_warm *st, frame_out *out) {
    const poise_pose *base = &c->base[f];
    int from_base = from == base;
    memset(out, 0, sizeof *out);
    eval_ctx x;
    memset(&x, 0, sizeof x);
    x.c = c, x.fe = fe;
    x.lbo = c->opt.lower_body;
    if (c->opt.planted_tradeoff) {
        x.lbo.tradeoff = POISE_LB_BLEND;
        x.lbo.knee_weight = 1 - c->contact_w[2 * f + !root];
    }
    x.upper = *base;
    for (int i = 0; i < POISE_ANGLE_COUNT; i++)
        x.upper.angle[i] += fe->dang[i];
    for (int s = 0; s < 2; s++) {
        int d = (s ? POISE_DOF_ELBOW_R_X : POISE_DOF_ELBOW_L_X) - 6;
        if (fe->dang[d] != 0) {
            double lo, hi;
            poise_dof_limits(d + 6, &lo, &hi);
            x.upper.angle[d] = fmin(hi, fmax(lo, x.upper.angle[d]));
        }
        if (fe->swivel[s] != 0) swivel_arm(c->body, &x.upper, s, fe->swivel[s]);
    }
    for (int r = 0; r < fe->nreach; r++)
        rs_arm_local(c->body, &x.upper, fe->reach[r].side, &x.wrist_local[r], &x.swivel0[r]);

    /* The base's own offsets (bounds and warm start are relative to them). */
    poise_lb_input base_in;
    poise_lower_body_read(c->body, base, root, &c->opt.lower_body, &base_in);
    if (from_base) {
        x.lb = base_in;
        for (int s = 0; s < 2; s++)
            x.lb.knee[s] += fe->knee[s];
        x.lb.pelvis_x += fe->pelvis[0];
        x.lb.pelvis_y += fe->pelvis[1];
        x.lb.pelvis_z += fe->pelvis[2];
    } else {
        /* A blend: its pelvis, knees and offsets, but the captured feet. */
        poise_lower_body_read(c->body, from, root, &c->opt.lower_body, &x.lb);
        x.lb.foot[0] = base_in.foot[0], x.lb.foot[1] = base_in.foot[1];
    }

    /* Target: the captured COM plus the shifts. */
    poise_vec2 target = c->base_com[f];
    target.x += fe->shift.x, target.y += fe->shift.y;

    /* Warm start: the previous frame's offsets relative to its base (or the
     * blend's own offsets), and its Jacobian for this root. */
    poise_balance_state bs;
    poise_balance_state_reset(&bs);
    bs.offset[0] = x.lb.ankle_offset_x, bs.offset[1] = x.lb.ankle_offset_z;
    if (st->valid) {
        if (from_base) bs.offset[0] += st->delta[0], bs.offset[1] += st->delta[1];
        memcpy(bs.J, st->J, sizeof bs.J);
        bs.J_valid = 1;
    }
    poise_balance_result br;
    poise_balance_options bo = c->opt.balance;
    bo.lo[0] += base_in.ankle_offset_x, bo.hi[0] += base_in.ankle_offset_x;
    bo.lo[1] += base_in.ankle_offset_z, bo.hi[1] += base_in.ankle_offset_z;
    /* Reach with torso help: the bend of the last reaching frame is the start. */
    const int help = fe->nreach > 0 && c->opt.reach_torso;
    double upper0[POISE_ANGLE_COUNT], amp[POISE_AMP_COUNT] = {0};
    if (help) {
        memcpy(upper0, x.upper.angle, sizeof upper0);
        if (st->amp_valid) memcpy(amp, st->amp, sizeof amp);
        rs_torso_apply_amp(&c->help, upper0, amp, &x.upper);
    }
    int status = poise_balance_search(&bo, target, balance_cb, &x, &bs, &br, NULL);
    if (help) {
        /* Rounds: the bend with the lower body held, then balance again, until the
         * shoulders stay where the held solve put them (the shape solver's reach
         * rounds, poise/shape_solver.h). */
        rs_reach_problem p;
        memset(&p, 0, sizeof p);
        p.body = c->body, p.help = &c->help, p.upper0 = upper0, p.nreach = fe->nreach;
        for (int r = 0; r < fe->nreach; r++) {
            p.side[r] = fe->reach[r].side, p.target[r] = fe->reach[r].target;
            p.weight[r] = fe->reach[r].weight, p.wrist_local[r] = x.wrist_local[r];
        }
        for (int round = 0; round < RS_REACH_ROUNDS; round++) {
            rs_reach_hold(&p, &x.pose);
            double prev[POISE_AMP_COUNT];
            memcpy(prev, amp, sizeof prev);
            rs_reach_optimize(&p, amp);
            if (memcmp(prev, amp, sizeof amp) == 0) break; /* balanced already */
            poise_vec3 sh[RS_MAX_REACH], t[RS_MAX_REACH];
            rs_reach_chain(&p, amp, sh, t);
            rs_torso_apply_amp(&c->help, upper0, amp, &x.upper);
            status = poise_balance_search(&bo, target, balance_cb, &x, &bs, &br, NULL);
            double moved = 0;
            for (int r = 0; r < fe->nreach; r++) {
                poise_vec3 a =
                    x.fk.joint[fe->reach[r].side ? POISE_SHOULDER_R : POISE_SHOULDER_L].pos;
                moved = fmax(moved, poise_v3_dist(a, sh[r]));
            }
            if (moved <= RS_REACH_SHOULDER_TOL) break;
        }
        out->reach_rounds = p.iterations;
        out->reach_evals = p.evals;
    }
    st->amp_valid = help;
    if (help) memcpy(st->amp, amp, sizeof amp);
    st->valid = bs.J_valid;
    st->delta[0] = bs.offset[0] - base_in.ankle_offset_x;
    st->delta[1] = bs.offset[1] - base_in.ankle_offset_z;
    if (bs.J_valid) memcpy(st->J, bs.J, sizeof st->J);

    out->pose = x.pose;
    out->target = target;
    out->com = br.com;
    out->failed = status != 0;
    out->evals = x.evals;
    out->reach_err[0] = out->reach_err[1] = NAN;
    for (int r = 0; r < fe->nreach; r++) {
        const rs_reach *R = &fe->reach[r];
        if (R->weight < 1) continue;
        double e =
            poise_v3_dist(x.fk.joint[R->side ? POISE_WRIST_R : POISE_WRIST_L].pos, R->target);
        double *slot = &out->reach_err[R->side];
        *slot = isnan(*slot) ? e : fmax(*slot, e);
    }
    out->has_gaze_err = 0;
    if (fe->ngaze && fe->gaze[fe->ngaze - 1].weight >= 1) {
        const rs_gaze *g = &fe->gaze[fe->ngaze - 1];
        const poise_xform *H = &x.fk.joint[POISE_HEAD];
        poise_vec3 fwd = poise_quat_rotate(H->rot, poise_v3(0, 0, 1));
        poise_vec3 d = poise_v3_sub(g->point, H->pos);
        double dn = poise_v3_norm(d);
        if (dn > 1e-9) {
            out->gaze_err = acos(fmax(-1, fmin(1, poise_v3_dot(fwd, d) / dn))) / POISE_DEG;
            out->has_gaze_err = 1;
        }
    }
}

/* a + (b - a) * w for poses (root rotation by slerp). */
static void blend_pose(const poise_pose *a, const poise_pose *b, double w, poise_pose *out) {
    out->root_pos = poise_v3_lerp(a->root_pos, b->root_pos, w);
    out->root_rot = poise_quat_slerp(a->root_rot, b->root_rot, w);
    for (int i = 0; i < POISE_ANGLE_COUNT; i++)
        out->angle[i] = a->angle[i] + (b->angle[i] - a->angle[i]) * w;
}

/* Solves frame f. Away from support switches: one solve on the support foot.
 * Within switch_half frames of a switch the lower-body solution depends on the
 * root (the IK trades the unreachable part of the request differently), so the
 * frame is solved on both roots, the two poses are cross-faded across the
 * switch, and the blend is read back and balanced again on the support foot:
 * the feet and the COM stay exact and the switch does not pop. */
static void solve_frame(const rs_ctx *c, int f, const rs_frame *fe, rs_warm warm[2],
                        poise_restyle_result *res) {
    int root = c->contacts->support[f];
    frame_out o;
    int sw = c->switch_at ? c->switch_at[f] : -1;
    if (sw < 0) {
        solve_root(c, f, fe, root, &c->base[f], &warm[root], &o);
    } else {
        /* sw = first frame on the new support; the window is [sw - H, sw + H). */
        int H = RS_SWITCH_HALF;
        int old_root = c->contacts->support[sw - 1], new_root = c->contacts->support[sw];
        double u = (f - (sw - H) + 0.5) / (2.0 * H);
        double w = u * u * (3 - 2 * u);
        frame_out a, b;
        solve_root(c, f, fe, old_root, &c->base[f], &warm[old_root], &a);
        solve_root(c, f, fe, new_root, &c->base[f], &warm[new_root], &b);
        poise_pose mid;
        blend_pose(&a.pose, &b.pose, w, &mid);
        rs_warm fix = warm[root];
        solve_root(c, f, fe, root, &mid, &fix, &o);
        o.evals += a.evals + b.evals;
        o.reach_evals += a.reach_evals + b.reach_evals;
    }
    res->poses[f] = o.pose;
    res->com_target[f] = o.target;
    res->com[f] = o.com;
    res->balance_failures += o.failed;
    res->frames_solved++;
    warm[0].evals += o.evals;
    if (fe->nreach && c->opt.reach_torso) {
        res->reach_frames++;
        res->reach_evals_mean += o.reach_evals; /* a sum until the end */
    }
    for (int s = 0; s < 2; s++)
        res->reach_error[f * 2 + s] = o.reach_err[s];
    if (o.has_gaze_err) res->gaze_error_max_deg = fmax(res->gaze_error_max_deg, o.gaze_err);
}

/* c->switch_at[f]: the first frame on the new support foot of the switch whose
 * cross-fade window [sw - H, sw + H) holds f, or -1. */
static int mark_switches(rs_ctx *c) {
    const int n = c->n, H = RS_SWITCH_HALF;
    c->switch_at = malloc(sizeof(int) * (size_t)n);
    if (!c->switch_at) return -1;
    for (int f = 0; f < n; f++)
        c->switch_at[f] = -1;
    for (int sw = 1; sw < n; sw++) {
        if (c->contacts->support[sw] == c->contacts->support[sw - 1]) continue;
        if (sw - H < 0 || sw + H > n) continue; /* too close to an end: a plain switch */
        for (int f = sw - H; f < sw + H; f++)
            c->switch_at[f] = sw;
    }
    return 0;
}

static int alloc_result(poise_restyle_result *r, int n) {
    r->poses = malloc(sizeof *r->poses * (size_t)n);
    r->touched = calloc((size_t)n, 1);
    r->blending = calloc((size_t)n, 1);
    r->com_target = malloc(sizeof *r->com_target * (size_t)n);
    r->com = malloc(sizeof *r->com * (size_t)n);
    r->target_inside = calloc((size_t)n, 1);
    r->reach_error = malloc(sizeof *r->reach_error * (size_t)n * 2);
    if (!r->poses || !r->touched || !r->blending || !r->com_target || !r->com ||
        !r->target_inside || !r->reach_error)
        return -1;
    for (int i = 0; i < 2 * n; i++)
        r->reach_error[i] = NAN;
    return 0;
}

int poise_restyle(const poise_body *body, const poise_pose *poses, int n, double frame_time,
                  const poise_edit *edit, const poise_restyle_options *opt_in,
                  poise_restyle_result *res, poise_error *err) {
    double t0 = now_s();
    memset(res, 0, sizeof *res);
    if (n < 1) return poise_error_set(err, "restyle: the clip has no frames");
    if (!(frame_time > 0)) return poise_error_set(err, "restyle: frame time must be > 0");
    if (rs_edit_check(edit, err)) return -1;
    rs_ctx c;
    memset(&c, 0, sizeof c);
    c.body = body, c.base = poses, c.n = n, c.frame_time = frame_time, c.edit = edit;
    if (opt_in)
        c.opt = *opt_in;
    else
        poise_restyle_options_default(&c.opt);
    res->nframes = n, res->frame_time = frame_time;
    int status = -1;
    if (alloc_result(res, n)) goto oom;
    if (poise_contacts_detect(body, poses, n, frame_time, &c.opt.contacts, &res->contacts, err))
        goto done;
    c.contacts = &res->contacts;
    c.base_com = malloc(sizeof *c.base_com * (size_t)n);
    c.contact_w = malloc(sizeof *c.contact_w * 2 * (size_t)n);
    c.support_w = malloc(sizeof *c.support_w * (size_t)n);
    if (!c.base_com || !c.contact_w || !c.support_w) goto oom;
    rs_contact_weights(c.contacts, frame_time, c.contact_w);
    rs_support_weights(c.contacts, frame_time, c.support_w);
    for (int f = 0; f < n; f++) {
        poise_fk fk;
        poise_fk_compute(body, &poses[f], &fk);
        poise_vec3 com = poise_body_com(body, &fk);
        c.base_com[f] = (poise_vec2){com.x, com.z};
    }
    if (edit->exaggerate != 1) {
        c.readback = malloc(sizeof *c.readback * (size_t)n);
        if (!c.readback || rs_readback_compute(&c, &res->readback)) goto oom;
        res->has_readback = 1;
    }
    if (mark_switches(&c)) goto oom;
    if (edit->nreach) rs_torso_help_init(body, &c.help);

    rs_warm warm[2];
    memset(warm, 0, sizeof warm);
    for (int f = 0; f < n; f++) {
        poise_fk fk;
        poise_fk_compute(body, &poses[f], &fk);
        rs_frame fe;
        if (build_frame(&c, f, &fk, &fe, err)) goto done;
        if (!fe.active && !c.opt.force_solve) {
            res->poses[f] = poses[f];
            res->com_target[f] = c.base_com[f];
            res->com[f] = c.base_com[f];
            warm[0].valid = warm[1].valid = 0;
            continue;
        }
        res->touched[f] = fe.active;
        solve_frame(&c, f, &fe, warm, res);
        if (!fe.active) { /* forced: report whether anything moved */
            res->touched[f] = memcmp(&res->poses[f], &poses[f], sizeof poses[f]) != 0;
        }
    }
    res->balance_evals_mean = res->frames_solved ? (double)warm[0].evals / res->frames_solved : 0;
    if (res->reach_frames) res->reach_evals_mean /= res->reach_frames;
    rs_metrics(&c, res);
    status = 0;
    goto done;
oom:
    poise_error_set(err, "restyle: out of memory");
done:
    free(c.readback);
    free(c.switch_at);
    free(c.base_com);
    free(c.contact_w);
    free(c.support_w);
    if (status) {
        poise_restyle_result_free(res);
        return -1;
    }
    res->time_s = now_s() - t0;
    return 0;
}
