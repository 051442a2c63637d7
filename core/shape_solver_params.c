/* Shape solver parameters: defaults, validation, and the by-name table shared by
 * the low-level parameter file (JSON) and reports. */
#include <jansson.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "poise/penalty.h"
#include "poise/shape_solver.h"
#include "poise/text_file.h"

/* ---- defaults ---- */

void poise_shape_params_default(const poise_body *body, poise_shape_params *p) {
    memset(p, 0, sizeof *p);
    p->torso.sagittal_class = POISE_SPINE_STRAIGHT;
    p->torso.coronal_class = POISE_SPINE_STRAIGHT;
    p->torso.collar_y_state = POISE_COLLAR_ALIGNED;
    p->torso.collar_z_state = POISE_COLLAR_ALIGNED;
    static const double steep[POISE_AMP_COUNT] = {0.5, 0.5, 1.0, 2.5, 2.5, 2.5};
    static const double bound[POISE_AMP_COUNT] = {3.0, 3.0, 1.6, 0.6, 0.6, 0.8};
    for (int i = 0; i < POISE_AMP_COUNT; i++) {
        poise_amp_term *a = &p->amp[i];
        a->weight = 1.0;
        a->width = 0.1;
        a->steepness = steep[i];
        a->asymmetry = 0;
        a->lo = -bound[i], a->hi = bound[i];
        a->fixed = 0;
    }
    poise_pose rest;
    poise_pose_rest(body, &rest);
    poise_lower_body_feet(body, &rest, p->feet);
    p->dominant = POISE_RIGHT;
    poise_lower_body_options_default(&p->lower_body);
    /* Balance at the rest stance's own COM projection: the zero shape vector is
     * then exactly the neutral pose. */
    poise_fk fk;
    poise_fk_compute(body, &rest, &fk);
    poise_vec3 com = poise_body_com(body, &fk);
    p->balance.mode = POISE_BALANCE_FEET;
    double u = 0.5, v = 0.3;
    poise_balance_uv(body, p->feet, p->dominant, (poise_vec2){com.x, com.z}, &u, &v);
    p->balance.u = u, p->balance.v = v;
    poise_balance_options_default(&p->balance_opt);
    p->reach_term.weight = 10;
    p->reach_term.fraction = 0.9;
    p->reach_term.steepness = 10;
    p->head_weight = 1.0;
    poise_head_options_default(&p->head);
    poise_optimizer_options_default(&p->opt);
    /* The paper's rules with tolerances in objective units (penalty 1 = the top
     * of a wall): "within tolerance of zero" at 1e-3, "no longer improving" when
     * an iteration gains less than 20% or 1e-4. With Powell's update a pass
     * along turned directions gains much more than a coordinate pass, so the
     * looser relative rule stops sooner at a lower objective than the unit
     * vectors at 5% (docs/shape-solver.md, bench_solver). */
    p->opt.pattern_move = 1;
    p->opt.powell = 1;
    p->opt.zero_tol = 1e-3;
    p->opt.rel_tol = 0.2;
    p->opt.abs_tol = 1e-4;
    p->reach_shoulder_tol = 3e-3;
    p->max_rounds = 6;
}

/* ---- validation ---- */

static int finite3(poise_vec3 v) {
    return isfinite(v.x) && isfinite(v.y) && isfinite(v.z);
}

/* The stance's torso capsule and head sphere: the rest pose carried onto the
 * feet (translation of the ankle midpoint and yaw of the ankle line). */
typedef struct body_volume {
    poise_vec3 a, b; /* capsule axis: pelvis joint to neck joint */
    double r;
    poise_vec3 head;
    double head_r;
} body_volume;

static body_volume stance_volume(const poise_body *body, const poise_xform feet[2]) {
    poise_pose rest;
    poise_fk fk;
    poise_pose_rest(body, &rest);
    poise_fk_compute(body, &rest, &fk);
    poise_vec3 mid_rest =
        poise_v3_lerp(fk.joint[POISE_ANKLE_L].pos, fk.joint[POISE_ANKLE_R].pos, 0.5);
    poise_vec3 mid = poise_v3_lerp(feet[0].pos, feet[1].pos, 0.5);
    poise_vec3 line = poise_v3_sub(feet[0].pos, feet[1].pos);
    double yaw = atan2(-line.z, line.x); /* rest line is +X */
    poise_quat q = poise_quat_about(1, yaw);
    body_volume v;
    poise_vec3 top = poise_v3_add(fk.joint[POISE_HEAD].pos, poise_v3(0, 0.05 * body->height, 0));
    v.a =
        poise_v3_add(mid, poise_quat_rotate(q, poise_v3_sub(fk.joint[POISE_PELVIS].pos, mid_rest)));
    v.b = poise_v3_add(mid, poise_quat_rotate(q, poise_v3_sub(fk.joint[POISE_NECK].pos, mid_rest)));
    v.head = poise_v3_add(mid, poise_quat_rotate(q, poise_v3_sub(top, mid_rest)));
    v.r = 0.065 * body->height;
    v.head_r = 0.06 * body->height;
    return v;
}

static double segment_distance(poise_vec3 p, poise_vec3 a, poise_vec3 b) {
    poise_vec3 ab = poise_v3_sub(b, a);
    double t = poise_v3_dot(poise_v3_sub(p, a), ab) / poise_v3_dot(ab, ab);
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    return poise_v3_dist(p, poise_v3_madd(a, ab, t));
}

int poise_shape_point_inside_body(const poise_body *body, const poise_xform feet[2], poise_vec3 pt,
                                  double *depth) {
    body_volume v = stance_volume(body, feet);
    double dc = v.r - segment_distance(pt, v.a, v.b);
    double dh = v.head_r - poise_v3_dist(pt, v.head);
    double d = fmax(dc, dh);
    if (depth) *depth = d;
    return d > 0;
}

static int check_num(double v, const char *name, poise_error *err) {
    if (!isfinite(v))
        return poise_error_set(err, "parameter %s is %g (must be a finite number)", name, v);
    return 0;
}

int poise_shape_params_check(const poise_body *body, const poise_shape_params *p,
                             poise_error *err) {
    if (poise_torso_check(&p->torso, err)) return poise_error_prefix(err, "parameters");
    const double desired[POISE_AMP_COUNT] = {p->torso.sagittal,   p->torso.coronal,
                                             p->torso.transverse, p->torso.collar_y,
                                             p->torso.collar_z,   p->torso.abdomen_x};
    for (int i = 0; i < POISE_AMP_COUNT; i++) {
        const poise_amp_term *a = &p->amp[i];
        const char *what = NULL;
        poise_penalty pen = poise_penalty_make(desired[i], a->width, a->steepness, a->asymmetry);
        if (!(a->weight >= 0) || !isfinite(a->weight))
            return poise_error_set(err, "penalty %s: weight %g must be >= 0", poise_amp_name(i),
                                   a->weight);
        if (poise_penalty_check(&pen, &what))
            return poise_error_set(err, "penalty %s: %s", poise_amp_name(i), what);
        if (!isfinite(a->lo) || !isfinite(a->hi) || !(a->lo <= desired[i] && desired[i] <= a->hi))
            return poise_error_set(err, "parameter %s = %g lies outside its bounds [%g, %g]",
                                   poise_amp_name(i), desired[i], a->lo, a->hi);
    }
    for (int s = 0; s < 2; s++) {
        if (!finite3(p->feet[s].pos) || !isfinite(p->feet[s].rot.w) ||
            !isfinite(p->feet[s].rot.x) || !isfinite(p->feet[s].rot.y) ||
            !isfinite(p->feet[s].rot.z))
            return poise_error_set(err, "foot %s frame is not finite", s ? "right" : "left");
    }
    if (p->dominant != POISE_LEFT && p->dominant != POISE_RIGHT)
        return poise_error_set(err, "dominant foot %d unknown (expected left or right)",
                               p->dominant);
    if (check_num(p->knee[0], "knee_l", err) || check_num(p->knee[1], "knee_r", err) ||
        check_num(p->pelvis[0], "pelvis_x", err) || check_num(p->pelvis[1], "pelvis_y", err) ||
        check_num(p->pelvis[2], "pelvis_z", err))
        return -1;
    if ((int)p->lower_body.tradeoff < POISE_LB_KNEES_EXACT ||
        p->lower_body.tradeoff > POISE_LB_BLEND)
        return poise_error_set(err, "lb_tradeoff %d unknown", (int)p->lower_body.tradeoff);
    if (!(p->lower_body.knee_weight >= 0 && p->lower_body.knee_weight <= 1))
        return poise_error_set(err, "lb_knee_weight %g outside [0, 1]", p->lower_body.knee_weight);
    if (p->balance.mode != POISE_BALANCE_FEET && p->balance.mode != POISE_BALANCE_WORLD)
        return poise_error_set(err, "balance_mode %d unknown (expected feet or world)",
                               (int)p->balance.mode);
    if (check_num(p->balance.u, "balance_u", err) || check_num(p->balance.v, "balance_v", err) ||
        check_num(p->balance.offset.x, "balance_offset_x", err) ||
        check_num(p->balance.offset.y, "balance_offset_z", err))
        return -1;
    if (!(p->balance_opt.tol > 0) || p->balance_opt.max_evals < 1)
        return poise_error_set(err, "balance_tol must be > 0 and balance_max_evals >= 1");
    static const char *const arm_names[2][4] = {
        {"arm_out_l", "arm_forward_l", "elbow_l", "swivel_l"},
        {"arm_out_r", "arm_forward_r", "elbow_r", "swivel_r"}};
    for (int s = 0; s < 2; s++) {
        const poise_arm_free *a = &p->arm[s];
        if (check_num(a->out, arm_names[s][0], err) ||
            check_num(a->forward, arm_names[s][1], err) ||
            check_num(a->bend, arm_names[s][2], err) || check_num(a->swivel, arm_names[s][3], err))
            return -1;
        if (p->reach[s].active) {
            poise_vec3 t = p->reach[s].target;
            double depth;
            if (!finite3(t))
                return poise_error_set(err, "reach %s target is not finite", s ? "right" : "left");
            if (poise_shape_point_inside_body(body, p->feet, t, &depth))
                return poise_error_set(err,
                                       "reach %s target (%.3f, %.3f, %.3f) m is inside the body "
                                       "(%.0f mm deep): place it outside the torso and head",
                                       s ? "right" : "left", t.x, t.y, t.z, depth * 1000);
        }
    }
    const poise_reach_term *rt = &p->reach_term;
    if (!(rt->weight >= 0) || !(rt->fraction > 0 && rt->fraction <= 1) || !(rt->steepness > 0) ||
        !isfinite(rt->weight) || !isfinite(rt->steepness))
        return poise_error_set(err, "reach penalty: weight >= 0, fraction in (0, 1], steepness > 0 "
                                    "expected");
    if (p->gaze_active) {
        double depth;
        if (!finite3(p->gaze_point)) return poise_error_set(err, "gaze point is not finite");
        if (poise_shape_point_inside_body(body, p->feet, p->gaze_point, &depth) &&
            poise_v3_dist(p->gaze_point, stance_volume(body, p->feet).head) < 0.06 * body->height)
            return poise_error_set(err, "gaze point (%.3f, %.3f, %.3f) m is inside the head",
                                   p->gaze_point.x, p->gaze_point.y, p->gaze_point.z);
    }
    if (!(p->head_weight >= 0 && p->head_weight <= 1))
        return poise_error_set(err, "head_weight %g outside [0, 1]", p->head_weight);
    if (!(p->head.neck_share >= 0 && p->head.neck_share <= 1))
        return poise_error_set(err, "neck_share %g outside [0, 1]", p->head.neck_share);
    const poise_optimizer_options *o = &p->opt;
    if (!(o->zero_tol >= 0) || !(o->rel_tol >= 0) || !(o->abs_tol >= 0) || !(o->line_tol > 0) ||
        o->max_iterations < 1 || o->max_evaluations < 1 || !(p->reach_shoulder_tol > 0) ||
        p->max_rounds < 1)
        return poise_error_set(err, "optimizer tolerances must be >= 0 (line_tol, "
                                    "reach_shoulder_tol > 0) and iteration caps >= 1");
    return 0;
}

/* ---- by name ---- */

typedef enum kind {
    K_NUM,      /* double */
    K_INT,      /* int (counts, 0/1 flags) */
    K_CLASS,    /* poise_spine_class */
    K_COLLAR,   /* poise_collar_state */
    K_SIDE,     /* int: left/right */
    K_MODE,     /* poise_balance_mode: feet/world */
    K_TRADEOFF, /* poise_lb_tradeoff */
    K_REACH,    /* poise_reach: null or [x, y, z] */
    K_FOOT,     /* poise_xform: {"position": [3], "rotation": [w, x, y, z]} */
} kind;

typedef struct entry {
    const char *name;
    kind k;
    size_t off;
    const char *doc; /* unit / meaning, for docs and `poise pose --help` */
} entry;

#define P(field) offsetof(poise_shape_params, field)
static const entry table[] = {
    {"sagittal_class", K_CLASS, P(torso.sagittal_class),
     "straight|large-s|large-c|small-s|small-c"},
    {"sagittal", K_NUM, P(torso.sagittal), "rad"},
    {"coronal_class", K_CLASS, P(torso.coronal_class), "straight|large-s|large-c|small-s|small-c"},
    {"coronal", K_NUM, P(torso.coronal), "rad"},
    {"transverse", K_NUM, P(torso.transverse), "rad, total twist"},
    {"abdomen_x", K_NUM, P(torso.abdomen_x), "rad"},
    {"collar_y_state", K_COLLAR, P(torso.collar_y_state), "aligned|opposed"},
    {"collar_y", K_NUM, P(torso.collar_y), "rad"},
    {"collar_z_state", K_COLLAR, P(torso.collar_z_state), "aligned|opposed"},
    {"collar_z", K_NUM, P(torso.collar_z), "rad"},
    {"dominant", K_SIDE, P(dominant), "left|right (root foot)"},
    {"knee_l", K_NUM, P(knee[0]), "rad"},
    {"knee_r", K_NUM, P(knee[1]), "rad"},
    {"pelvis_x", K_NUM, P(pelvis[0]), "rad"},
    {"pelvis_y", K_NUM, P(pelvis[1]), "rad"},
    {"pelvis_z", K_NUM, P(pelvis[2]), "rad"},
    {"lb_tradeoff", K_TRADEOFF, P(lower_body.tradeoff), "knees-exact|pelvis-exact|blend"},
    {"lb_knee_weight", K_NUM, P(lower_body.knee_weight), "[0, 1]"},
    {"lb_fallback_angle", K_NUM, P(lower_body.fallback_angle), "rad"},
    {"lb_pelvis_yaw_world", K_INT, P(lower_body.pelvis_yaw_world), "0|1"},
    {"foot_l", K_FOOT, P(feet[0]), "ankle frame"},
    {"foot_r", K_FOOT, P(feet[1]), "ankle frame"},
    {"balance_mode", K_MODE, P(balance.mode), "feet|world"},
    {"balance_u", K_NUM, P(balance.u), "0 root foot .. 1 free foot"},
    {"balance_v", K_NUM, P(balance.v), "0 heels .. 1 toes"},
    {"balance_offset_x", K_NUM, P(balance.offset.x), "m"},
    {"balance_offset_z", K_NUM, P(balance.offset.y), "m"},
    {"balance_tol", K_NUM, P(balance_opt.tol), "m"},
    {"balance_max_evals", K_INT, P(balance_opt.max_evals), "count"},
    {"arm_out_l", K_NUM, P(arm[0].out), "rad"},
    {"arm_forward_l", K_NUM, P(arm[0].forward), "rad"},
    {"elbow_l", K_NUM, P(arm[0].bend), "rad"},
    {"swivel_l", K_NUM, P(arm[0].swivel), "rad"},
    {"arm_out_r", K_NUM, P(arm[1].out), "rad"},
    {"arm_forward_r", K_NUM, P(arm[1].forward), "rad"},
    {"elbow_r", K_NUM, P(arm[1].bend), "rad"},
    {"swivel_r", K_NUM, P(arm[1].swivel), "rad"},
    {"reach_l", K_REACH, P(reach[0]), "null or [x, y, z] m"},
    {"reach_r", K_REACH, P(reach[1]), "null or [x, y, z] m"},
    {"reach_weight", K_NUM, P(reach_term.weight), ""},
    {"reach_fraction", K_NUM, P(reach_term.fraction), "of full reach"},
    {"reach_steepness", K_NUM, P(reach_term.steepness), "relative to full reach"},
    {"head_weight", K_NUM, P(head_weight), "[0, 1]"},
    {"neck_share", K_NUM, P(head.neck_share), "[0, 1]"},
    {"opt_zero_tol", K_NUM, P(opt.zero_tol), ""},
    {"opt_rel_tol", K_NUM, P(opt.rel_tol), ""},
    {"opt_abs_tol", K_NUM, P(opt.abs_tol), ""},
    {"opt_line_tol", K_NUM, P(opt.line_tol), "rad"},
    {"opt_max_iterations", K_INT, P(opt.max_iterations), "count"},
    {"opt_max_evaluations", K_INT, P(opt.max_evaluations), "count"},
    {"opt_pattern_move", K_INT, P(opt.pattern_move), "0|1"},
    {"opt_powell", K_INT, P(opt.powell), "0|1"},
    {"reach_shoulder_tol", K_NUM, P(reach_shoulder_tol), "m"},
    {"max_rounds", K_INT, P(max_rounds), "count"},
};
#undef P
#define NTABLE (sizeof table / sizeof table[0])

static const char *const side_names[2] = {"left", "right"};
static const char *const mode_names[2] = {"feet", "world"};
static const char *const tradeoff_names[3] = {"knees-exact", "pelvis-exact", "blend"};

static int name_index(const char *const *names, int n, const char *s) {
    for (int i = 0; i < n; i++)
        if (!strcmp(names[i], s)) return i;
    return -1;
}

static json_t *vec3_json(poise_vec3 v) {
    return json_pack("[fff]", v.x, v.y, v.z);
}

void *poise_shape_params_to_json(const poise_shape_params *p) {
    json_t *o = json_object();
    if (!o) return NULL;
    const char *base = (const char *)p;
    for (size_t i = 0; i < NTABLE; i++) {
        const entry *e = &table[i];
        const void *f = base + e->off;
        json_t *v = NULL;
        switch (e->k) {
        case K_NUM:
            v = json_real(*(const double *)f);
            break;
        case K_INT:
            v = json_integer(*(const int *)f);
            break;
        case K_CLASS:
            v = json_string(poise_spine_class_name(*(const poise_spine_class *)f));
            break;
        case K_COLLAR:
            v = json_string(poise_collar_state_name(*(const poise_collar_state *)f));
            break;
        case K_SIDE:
            v = json_string(side_names[*(const int *)f ? 1 : 0]);
            break;
        case K_MODE:
            v = json_string(mode_names[*(const poise_balance_mode *)f ? 1 : 0]);
            break;
        case K_TRADEOFF:
            v = json_string(tradeoff_names[*(const poise_lb_tradeoff *)f % 3]);
            break;
        case K_REACH: {
            const poise_reach *r = f;
            v = r->active ? vec3_json(r->target) : json_null();
            break;
        }
        case K_FOOT: {
            const poise_xform *x = f;
            v = json_pack("{s:o,s:[ffff]}", "position", vec3_json(x->pos), "rotation", x->rot.w,
                          x->rot.x, x->rot.y, x->rot.z);
            break;
        }
        }
        json_object_set_new(o, e->name, v ? v : json_null());
    }
    json_object_set_new(o, "gaze", p->gaze_active ? vec3_json(p->gaze_point) : json_null());
    json_t *pen = json_object();
    for (int i = 0; i < POISE_AMP_COUNT; i++) {
        const poise_amp_term *a = &p->amp[i];
        json_object_set_new(pen, poise_amp_name(i),
                            json_pack("{s:f,s:f,s:f,s:f,s:f,s:f,s:b}", "weight", a->weight, "width",
                                      a->width, "steepness", a->steepness, "asymmetry",
                                      a->asymmetry, "lo", a->lo, "hi", a->hi, "fixed", a->fixed));
    }
    json_object_set_new(o, "penalty", pen);
    return o;
}

static int read_vec3(json_t *v, poise_vec3 *out) {
    if (!json_is_array(v) || json_array_size(v) != 3) return -1;
    double a[3];
    for (int i = 0; i < 3; i++) {
        json_t *x = json_array_get(v, i);
        if (!json_is_number(x)) return -1;
        a[i] = json_number_value(x);
    }
    *out = poise_v3(a[0], a[1], a[2]);
    return 0;
}

static int read_named(json_t *v, const char *key, const char *const *names, int n, int *out,
                      const char *expect, poise_error *err) {
    int idx = json_is_string(v) ? name_index(names, n, json_string_value(v)) : -1;
    if (idx < 0)
        return poise_error_set(err, "%s: expected one of %s, got %s", key, expect,
                               json_is_string(v) ? json_string_value(v) : "a non-string");
    *out = idx;
    return 0;
}

static int read_entry(const entry *e, json_t *v, poise_shape_params *p, poise_error *err) {
    void *f = (char *)p + e->off;
    int idx = -1;
    switch (e->k) {
    case K_NUM:
        if (!json_is_number(v)) return poise_error_set(err, "%s: expected a number", e->name);
        *(double *)f = json_number_value(v);
        if (!isfinite(*(double *)f)) return poise_error_set(err, "%s: not finite", e->name);
        return 0;
    case K_INT:
        if (json_is_boolean(v)) {
            *(int *)f = json_is_true(v);
            return 0;
        }
        if (!json_is_integer(v)) return poise_error_set(err, "%s: expected an integer", e->name);
        *(int *)f = (int)json_integer_value(v);
        return 0;
    case K_CLASS:
        idx = json_is_string(v) ? poise_spine_class_from_name(json_string_value(v)) : -1;
        if (idx < 0)
            return poise_error_set(err,
                                   "%s: unknown spine class %s (expected straight, large-s, "
                                   "large-c, small-s or small-c)",
                                   e->name,
                                   json_is_string(v) ? json_string_value(v) : "(not a string)");
        *(poise_spine_class *)f = (poise_spine_class)idx;
        return 0;
    case K_COLLAR:
        idx = json_is_string(v) ? poise_collar_state_from_name(json_string_value(v)) : -1;
        if (idx < 0)
            return poise_error_set(err, "%s: unknown collar state (expected aligned or opposed)",
                                   e->name);
        *(poise_collar_state *)f = (poise_collar_state)idx;
        return 0;
    case K_SIDE:
        if (read_named(v, e->name, side_names, 2, &idx, "left, right", err)) return -1;
        *(int *)f = idx;
        return 0;
    case K_MODE:
        if (read_named(v, e->name, mode_names, 2, &idx, "feet, world", err)) return -1;
        *(poise_balance_mode *)f = (poise_balance_mode)idx;
        return 0;
    case K_TRADEOFF:
        if (read_named(v, e->name, tradeoff_names, 3, &idx, "knees-exact, pelvis-exact, blend",
                       err))
            return -1;
        *(poise_lb_tradeoff *)f = (poise_lb_tradeoff)idx;
        return 0;
    case K_REACH: {
        poise_reach *r = f;
        if (json_is_null(v) || json_is_false(v)) {
            r->active = 0;
            return 0;
        }
        if (read_vec3(v, &r->target))
            return poise_error_set(err, "%s: expected null or [x, y, z] (metres)", e->name);
        r->active = 1;
        return 0;
    }
    case K_FOOT: {
        poise_xform *x = f;
        json_t *pos = json_object_get(v, "position"), *rot = json_object_get(v, "rotation");
        if (!json_is_object(v) || read_vec3(pos, &x->pos) || !json_is_array(rot) ||
            json_array_size(rot) != 4)
            return poise_error_set(err,
                                   "%s: expected {\"position\": [x, y, z], \"rotation\": [w, x, "
                                   "y, z]}",
                                   e->name);
        double q[4];
        for (int i = 0; i < 4; i++) {
            json_t *c = json_array_get(rot, i);
            if (!json_is_number(c))
                return poise_error_set(err, "%s: rotation must be numbers", e->name);
            q[i] = json_number_value(c);
        }
        poise_quat qq = {q[0], q[1], q[2], q[3]};
        x->rot = poise_quat_normalize(qq);
        return 0;
    }
    }
    return -1;
}

static int read_penalty(json_t *v, poise_shape_params *p, poise_error *err) {
    if (!json_is_object(v))
        return poise_error_set(err, "penalty: expected an object of amplitudes");
    const char *key;
    json_t *val;
    json_object_foreach(v, key, val) {
        int i = -1;
        for (int a = 0; a < POISE_AMP_COUNT; a++)
            if (!strcmp(key, poise_amp_name(a))) i = a;
        if (i < 0)
            return poise_error_set(err,
                                   "penalty: unknown amplitude %s (expected sagittal, coronal, "
                                   "transverse, collar_y, collar_z, abdomen_x)",
                                   key);
        if (!json_is_object(val))
            return poise_error_set(err, "penalty.%s: expected an object", key);
        const char *k2;
        json_t *v2;
        poise_amp_term *t = &p->amp[i];
        json_object_foreach(val, k2, v2) {
            double *dst = !strcmp(k2, "weight")      ? &t->weight
                          : !strcmp(k2, "width")     ? &t->width
                          : !strcmp(k2, "steepness") ? &t->steepness
                          : !strcmp(k2, "asymmetry") ? &t->asymmetry
                          : !strcmp(k2, "lo")        ? &t->lo
                          : !strcmp(k2, "hi")        ? &t->hi
                                                     : NULL;
            if (!strcmp(k2, "fixed")) {
                if (!json_is_boolean(v2) && !json_is_integer(v2))
                    return poise_error_set(err, "penalty.%s.fixed: expected true or false", key);
                t->fixed = json_is_true(v2) || (json_is_integer(v2) && json_integer_value(v2));
                continue;
            }
            if (!dst)
                return poise_error_set(err,
                                       "penalty.%s: unknown field %s (expected weight, width, "
                                       "steepness, asymmetry, lo, hi, fixed)",
                                       key, k2);
            if (!json_is_number(v2))
                return poise_error_set(err, "penalty.%s.%s: expected a number", key, k2);
            *dst = json_number_value(v2);
        }
    }
    return 0;
}

static int apply_json(json_t *root, poise_shape_params *p, poise_error *err) {
    if (!json_is_object(root)) return poise_error_set(err, "expected a JSON object of parameters");
    const char *key;
    json_t *v;
    json_object_foreach(root, key, v) {
        if (!strcmp(key, "penalty")) {
            if (read_penalty(v, p, err)) return -1;
            continue;
        }
        if (!strcmp(key, "gaze")) {
            if (json_is_null(v) || json_is_false(v)) {
                p->gaze_active = 0;
            } else {
                if (read_vec3(v, &p->gaze_point))
                    return poise_error_set(err, "gaze: expected null or [x, y, z] (metres)");
                p->gaze_active = 1;
            }
            continue;
        }
        if (key[0] == '$' || !strcmp(key, "comment")) continue; /* "$schema", comments */
        const entry *e = NULL;
        for (size_t i = 0; i < NTABLE; i++)
            if (!strcmp(table[i].name, key)) e = &table[i];
        if (!e)
            return poise_error_set(err, "unknown parameter %s (docs/shape-solver.md lists them)",
                                   key);
        if (read_entry(e, v, p, err)) return -1;
    }
    return 0;
}

int poise_shape_params_parse(const char *text, const char *name, poise_shape_params *p,
                             poise_error *err) {
    json_error_t je;
    json_t *root = json_loads(text, JSON_REJECT_DUPLICATES, &je);
    if (!root) return poise_error_set(err, "%s:%d:%d: %s", name, je.line, je.column, je.text);
    poise_shape_params tmp = *p;
    int rc = apply_json(root, &tmp, err);
    json_decref(root);
    if (rc) return poise_error_prefix(err, "%s", name);
    *p = tmp;
    return 0;
}

int poise_shape_params_load(const char *path, poise_shape_params *p, poise_error *err) {
    char *text;
    size_t len;
    if (poise_text_file_read(path, 0, &text, &len, err)) return -1;
    json_error_t je;
    json_t *root = json_loadb(text, len, JSON_REJECT_DUPLICATES, &je);
    free(text);
    if (!root) {
        if (je.line < 1) return poise_error_set(err, "%s: %s", path, je.text);
        return poise_error_set(err, "%s:%d:%d: %s", path, je.line, je.column, je.text);
    }
    poise_shape_params tmp = *p;
    int rc = apply_json(root, &tmp, err);
    json_decref(root);
    if (rc) return poise_error_prefix(err, "%s", path);
    *p = tmp;
    return 0;
}
