/* Shape sets: procedural evaluation (paper section 6). The JSON schema lives in
 * shape_set_json.c, the built-in sets in shape_set_builtin.c. */
#include "poise/shape_set.h"

#include <math.h>
#include <string.h>

static const char *const param_names[POISE_SHAPE_DIM] = {
    "sagittal",      "coronal",  "transverse", "collar_y",  "collar_z",  "abdomen_x",
    "pelvis_x",      "pelvis_y", "pelvis_z",   "knee_l",    "knee_r",    "balance_u",
    "balance_v",     "shift_x",  "shift_z",    "arm_out_l", "arm_out_r", "arm_forward_l",
    "arm_forward_r", "elbow_l",  "elbow_r",    "swivel_l",  "swivel_r",  "head_weight"};

const char *poise_shape_param_name(int p) {
    return p >= 0 && p < POISE_SHAPE_DIM ? param_names[p] : "?";
}

int poise_shape_param_from_name(const char *name) {
    for (int p = 0; p < POISE_SHAPE_DIM; p++)
        if (!strcmp(param_names[p], name)) return p;
    return -1;
}

static const char *const state_names[POISE_SHAPE_STATE_COUNT] = {"sagittal_class", "coronal_class",
                                                                 "collar_y_state", "collar_z_state",
                                                                 "dominant",       "gaze_object"};

const char *poise_shape_state_name(int s) {
    return s >= 0 && s < POISE_SHAPE_STATE_COUNT ? state_names[s] : "?";
}

const char *poise_shape_state_value_name(int s, int v) {
    switch (s) {
    case POISE_ST_SAGITTAL_CLASS:
    case POISE_ST_CORONAL_CLASS:
        return poise_spine_class_name((poise_spine_class)v);
    case POISE_ST_COLLAR_Y:
    case POISE_ST_COLLAR_Z:
        return poise_collar_state_name((poise_collar_state)v);
    case POISE_ST_DOMINANT:
        return v == POISE_LEFT ? "left" : v == POISE_RIGHT ? "right" : "?";
    case POISE_ST_GAZE_OBJECT:
        return v ? "true" : "false";
    default:
        return "?";
    }
}

static const char *const dir_names[POISE_DIR_COUNT] = {"none",  "x",     "z",       "-x",      "-z",
                                                       "abs-x", "abs-z", "bearing", "-bearing"};

const char *poise_shape_dir_name(int d) {
    return d >= 0 && d < POISE_DIR_COUNT ? dir_names[d] : "?";
}

/* ---- curves ---- */

/* Curve value and slope at u in [0, 1]. */
static double kind_eval(poise_curve_kind k, double u, double *slope) {
    switch (k) {
    case POISE_CURVE_EASE_IN:
        *slope = 2 * u;
        return u * u;
    case POISE_CURVE_EASE_OUT:
        *slope = 2 * (1 - u);
        return 1 - (1 - u) * (1 - u);
    case POISE_CURVE_SMOOTH:
        *slope = 6 * u * (1 - u);
        return u * u * (3 - 2 * u);
    default:
        *slope = 1;
        return u;
    }
}

/* The full curve c(u) for u >= 0: bias, then onset, then kind; linear beyond 1
 * with the slope at 1 (C1 continuation). */
static double curve_eval(const poise_shape_curve *c, double u) {
    double g = (c->bias > 0 && c->bias < 1 && c->bias != 0.5) ? log(c->bias) / log(0.5) : 1.0;
    double a = c->onset > 0 && c->onset < 1 ? c->onset : 0.0;
    /* w(u) = onset-mapped biased u on [0, 1] */
    double ub, dub; /* biased u and its slope at 1 */
    if (u <= 1) {
        ub = g == 1.0 ? u : pow(u, g);
        dub = g;
    } else {
        ub = 1 + g * (u - 1);
        dub = g;
    }
    double w = ub <= a ? 0 : (ub - a) / (1 - a);
    double dw = dub / (1 - a);
    if (u <= 1 && w <= 1) {
        double s;
        return kind_eval(c->kind, w, &s);
    }
    double s1;
    double v1 = kind_eval(c->kind, 1.0, &s1);
    /* beyond: linear from w = 1 with the kind's slope at 1 */
    (void)dw;
    return v1 + s1 * (w - 1);
}

/* ---- evaluation ---- */

static double dir_factor(poise_shape_dir d, double dx, double dz) {
    switch (d) {
    case POISE_DIR_X:
        return dx;
    case POISE_DIR_Z:
        return dz;
    case POISE_DIR_NEG_X:
        return -dx;
    case POISE_DIR_NEG_Z:
        return -dz;
    case POISE_DIR_ABS_X:
        return fabs(dx);
    case POISE_DIR_ABS_Z:
        return fabs(dz);
    case POISE_DIR_BEARING:
        return (dx == 0 && dz == 0) ? 0 : atan2(dx, dz);
    case POISE_DIR_NEG_BEARING:
        return (dx == 0 && dz == 0) ? 0 : -atan2(dx, dz);
    default:
        return 1.0;
    }
}

/* Character frame of the feet: origin between the ankles on the floor, X from
 * the right ankle to the left (horizontal), Z = X x Y... facing. */
static void feet_frame(const poise_xform feet[2], poise_vec3 *origin, poise_vec3 *ex,
                       poise_vec3 *ez) {
    poise_vec3 mid = poise_v3_lerp(feet[0].pos, feet[1].pos, 0.5);
    poise_vec3 line = poise_v3_sub(feet[0].pos, feet[1].pos);
    line.y = 0;
    double n = poise_v3_norm(line);
    *ex = n > 1e-9 ? poise_v3_scale(line, 1 / n) : poise_v3(1, 0, 0);
    *ez = poise_v3(-ex->z, 0, ex->x); /* X x Y for Y up: (x,0,z) x (0,1,0) = (-z, 0, x) */
    *origin = poise_v3(mid.x, 0, mid.z);
}

/* Value of one parameter at a non-negative intensity magnitude m on one side
 * (sign +1 / -1): piecewise-linear through (0, 0) and that side's keys at the
 * curve-reshaped intensity, extrapolated beyond. Returns 0 when no key on that
 * side sets the parameter; *found says whether one did. */
static double side_value(const poise_shape_set *set, int p, double m, int sign, int *found) {
    double t[POISE_SHAPE_MAX_KEYS + 1], v[POISE_SHAPE_MAX_KEYS + 1];
    int n = 0;
    t[n] = 0, v[n] = 0, n++;
    for (int k = 0; k < set->nkeys; k++) {
        const poise_shape_key *key = &set->keys[k];
        if (!key->has[p] || (key->at > 0) != (sign > 0)) continue;
        /* insert sorted by |at| */
        double a = fabs(key->at);
        int j = n++;
        while (j > 1 && t[j - 1] > a)
            t[j] = t[j - 1], v[j] = v[j - 1], j--;
        t[j] = a, v[j] = key->value[p];
    }
    *found = n > 1;
    if (n == 1) return 0;
    double T = t[n - 1];
    double s = T * curve_eval(&set->curve[p], m / T);
    int j = 1;
    while (j < n - 1 && s > t[j])
        j++;
    /* segment [t[j-1], t[j]], extrapolated beyond the last */
    double f = (s - t[j - 1]) / (t[j] - t[j - 1]);
    return v[j - 1] + f * (v[j] - v[j - 1]);
}

static int has_negative_keys(const poise_shape_set *set) {
    for (int k = 0; k < set->nkeys; k++)
        if (set->keys[k].at < 0) return 1;
    return 0;
}

int poise_shape_set_eval(const poise_shape_set *set, double i, const poise_vec3 *object,
                         const poise_xform feet[2], poise_shape_vector *out, poise_error *err) {
    memset(out, 0, sizeof *out);
    if (!isfinite(i))
        return poise_error_set(err, "shape set %s: intensity %g is not a number", set->name, i);
    if (i < set->min_intensity - 1e-12 || i > set->max_intensity + 1e-12)
        return poise_error_set(err, "shape set %s: intensity %g outside its range [%g, %g]",
                               set->name, i, set->min_intensity, set->max_intensity);
    poise_vec3 origin, ex, ez;
    feet_frame(feet, &origin, &ex, &ez);
    poise_vec3 obj;
    if (object) {
        if (!isfinite(object->x) || !isfinite(object->y) || !isfinite(object->z))
            return poise_error_set(err, "shape set %s: object position is not finite", set->name);
        obj = *object;
    } else {
        poise_vec3 d = set->default_object;
        obj = poise_v3_add(origin,
                           poise_v3_add(poise_v3_add(poise_v3_scale(ex, d.x), poise_v3(0, d.y, 0)),
                                        poise_v3_scale(ez, d.z)));
    }
    poise_vec3 rel = poise_v3_sub(obj, origin);
    double dx = poise_v3_dot(rel, ex), dz = poise_v3_dot(rel, ez), n = hypot(dx, dz);
    if (n > 1e-9)
        dx /= n, dz /= n;
    else
        dx = dz = 0;
    out->has_object = set->has_object || object != NULL;
    out->object = obj;
    int anticipate = i < 0 && !has_negative_keys(set);
    for (int p = 0; p < POISE_SHAPE_DIM; p++) {
        int found;
        double val;
        if (anticipate)
            val = -set->anticipation * side_value(set, p, -i, +1, &found);
        else
            val = side_value(set, p, fabs(i), i >= 0 ? +1 : -1, &found);
        out->v[p] = val * dir_factor(set->dir[p], dx, dz);
        /* a steep key extrapolated over a wide range overflows (fuzz_shape_set) */
        if (!isfinite(out->v[p]))
            return poise_error_set(err,
                                   "shape set %s: %s is not finite at intensity %g (a key too "
                                   "steep for the intensity range)",
                                   set->name, poise_shape_param_name(p), i);
    }
    for (int s = 0; s < POISE_SHAPE_STATE_COUNT; s++)
        out->states[s] = set->states[s];
    for (int k = 0; k < set->nswitches; k++) {
        const poise_shape_switch *sw = &set->switches[k];
        out->states[sw->state] = i < sw->at ? sw->below : sw->above;
    }
    return 0;
}

int poise_shape_set_switch_points(const poise_shape_set *set, double *at) {
    int n = 0;
    for (int k = 0; k < set->nswitches; k++) {
        double a = set->switches[k].at;
        int dup = 0;
        for (int j = 0; j < n; j++)
            if (at[j] == a) dup = 1;
        if (dup) continue;
        int j = n++;
        while (j > 0 && at[j - 1] > a)
            at[j] = at[j - 1], j--;
        at[j] = a;
    }
    return n;
}

int poise_shape_set_drives(const poise_shape_set *set, int p) {
    for (int k = 0; k < set->nkeys; k++)
        if (set->keys[k].has[p] && set->keys[k].value[p] != 0) return 1;
    return 0;
}

void poise_shape_vector_apply(const poise_shape_vector *vec, const poise_shape_params *base,
                              poise_shape_params *out) {
    if (out != base) *out = *base;
    const double *v = vec->v;
    const int *st = vec->states;
    poise_torso *t = &out->torso;
    if (st[POISE_ST_SAGITTAL_CLASS] >= 0)
        t->sagittal_class = (poise_spine_class)st[POISE_ST_SAGITTAL_CLASS];
    if (st[POISE_ST_CORONAL_CLASS] >= 0)
        t->coronal_class = (poise_spine_class)st[POISE_ST_CORONAL_CLASS];
    if (st[POISE_ST_COLLAR_Y] >= 0) t->collar_y_state = (poise_collar_state)st[POISE_ST_COLLAR_Y];
    if (st[POISE_ST_COLLAR_Z] >= 0) t->collar_z_state = (poise_collar_state)st[POISE_ST_COLLAR_Z];
    if (st[POISE_ST_DOMINANT] >= 0) out->dominant = st[POISE_ST_DOMINANT];
    t->sagittal += v[POISE_SP_SAGITTAL];
    t->coronal += v[POISE_SP_CORONAL];
    t->transverse += v[POISE_SP_TRANSVERSE];
    t->collar_y += v[POISE_SP_COLLAR_Y];
    t->collar_z += v[POISE_SP_COLLAR_Z];
    t->abdomen_x += v[POISE_SP_ABDOMEN_X];
    out->pelvis[0] += v[POISE_SP_PELVIS_X];
    out->pelvis[1] += v[POISE_SP_PELVIS_Y];
    out->pelvis[2] += v[POISE_SP_PELVIS_Z];
    out->knee[0] += v[POISE_SP_KNEE_L];
    out->knee[1] += v[POISE_SP_KNEE_R];
    if (out->balance.mode == POISE_BALANCE_FEET) {
        out->balance.u += v[POISE_SP_BALANCE_U];
        out->balance.v += v[POISE_SP_BALANCE_V];
    }
    /* Character-frame shift -> world offset. */
    poise_vec3 origin, ex, ez;
    feet_frame(out->feet, &origin, &ex, &ez);
    poise_vec3 sh = poise_v3_add(poise_v3_scale(ex, v[POISE_SP_SHIFT_X]),
                                 poise_v3_scale(ez, v[POISE_SP_SHIFT_Z]));
    out->balance.offset.x += sh.x;
    out->balance.offset.y += sh.z;
    out->arm[0].out += v[POISE_SP_ARM_OUT_L];
    out->arm[1].out += v[POISE_SP_ARM_OUT_R];
    out->arm[0].forward += v[POISE_SP_ARM_FORWARD_L];
    out->arm[1].forward += v[POISE_SP_ARM_FORWARD_R];
    out->arm[0].bend += v[POISE_SP_ELBOW_L];
    out->arm[1].bend += v[POISE_SP_ELBOW_R];
    out->arm[0].swivel += v[POISE_SP_SWIVEL_L];
    out->arm[1].swivel += v[POISE_SP_SWIVEL_R];
    if (st[POISE_ST_GAZE_OBJECT] == 1 && vec->has_object && !base->gaze_active) {
        double w = v[POISE_SP_HEAD_WEIGHT];
        out->gaze_active = 1;
        out->gaze_point = vec->object;
        out->head_weight = w < 0 ? 0 : w > 1 ? 1 : w;
    }
}

void poise_shape_vector_anticipate(const poise_shape_vector *v, double reduce,
                                   poise_shape_vector *out) {
    if (out != v) *out = *v;
    for (int p = 0; p < POISE_SHAPE_DIM; p++)
        out->v[p] = -reduce * v->v[p];
}

/* splitmix64: a stateless-per-call generator (no global state). */
static unsigned long long splitmix(unsigned long long x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

void poise_shape_vector_perturb(const poise_shape_vector *v, unsigned long long seed, double scale,
                                const poise_shape_set *only_driven, poise_shape_vector *out) {
    if (out != v) *out = *v;
    for (int p = 0; p < POISE_SHAPE_DIM; p++) {
        if (only_driven && !poise_shape_set_drives(only_driven, p)) continue;
        double floor = p == POISE_SP_HEAD_WEIGHT                              ? 0.0
                       : (p == POISE_SP_BALANCE_U || p == POISE_SP_BALANCE_V) ? 0.02
                       : (p == POISE_SP_SHIFT_X || p == POISE_SP_SHIFT_Z)     ? 0.005
                                                                              : 0.05;
        unsigned long long r = splitmix(seed * 0x100000001B3ull + (unsigned long long)p);
        double n = (double)(r >> 11) / 9007199254740992.0 * 2.0 - 1.0; /* [-1, 1) */
        out->v[p] = v->v[p] + scale * (fabs(v->v[p]) + floor) * n;
    }
}
