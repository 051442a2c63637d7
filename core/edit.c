/* Edit files (poise/edit.h, docs/edit-files.md): JSON with line/column errors. */
#define _POSIX_C_SOURCE 200809L
#include "poise/edit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "poise/json_loc.h"
#include "poise/rigmap.h"
#include "poise/text_file.h"
#include "poise/torso.h"

typedef struct parser {
    const poise_jdoc *doc;
    const poise_edit_context *ctx;
    double scale; /* frames per file time unit */
} parser;

int poise_edit_point_from_name(const char *name, const poise_edit_context *ctx, poise_point *pt,
                               poise_error *err) {
    memset(pt, 0, sizeof *pt);
    int t = poise_rigmap_target_from_name(name);
    if (t >= 0) {
        pt->kind = POISE_POINT_JOINT;
        pt->target = t;
        return 0;
    }
    if (ctx && ctx->joint && !ctx->joint(ctx->user, name, &pt->track)) {
        pt->kind = POISE_POINT_TRACK;
        return 0;
    }
    return poise_error_set(err,
                           "unknown joint '%s' (expected a canonical joint or end site such as "
                           "'wrist_r' or 'hand_l'%s)",
                           name, ctx && ctx->joint ? ", or a joint of the clip" : "");
}

int poise_edit_load_set(const char *name, const char *dir, poise_shape_set *set, poise_error *err) {
    for (int i = 0; i < poise_shape_set_builtin_count(); i++)
        if (!strcmp(name, poise_shape_set_builtin_name(i)))
            return poise_shape_set_builtin(name, set, err);
    if (!strchr(name, '/') && !strstr(name, ".json")) {
        char known[512] = "";
        for (int i = 0; i < poise_shape_set_builtin_count(); i++) {
            if (i) strncat(known, ", ", sizeof known - strlen(known) - 1);
            strncat(known, poise_shape_set_builtin_name(i), sizeof known - strlen(known) - 1);
        }
        return poise_error_set(err, "unknown shape set '%s' (built in: %s; or a .json file)", name,
                               known);
    }
    char path[4096];
    if (dir && name[0] != '/')
        snprintf(path, sizeof path, "%s/%s", dir, name);
    else
        snprintf(path, sizeof path, "%s", name);
    return poise_shape_set_load(path, set, err);
}

static int fail_at(const parser *P, const json_t *obj, const char *key, poise_error *err,
                   const char *msg) {
    poise_jpos at = key ? poise_jdoc_value_at(P->doc, obj, key) : poise_jdoc_at(P->doc, obj);
    return poise_jdoc_fail(P->doc, at, err, "%s", msg);
}

/* A point: [x, y, z] or a joint name. */
static int parse_point(const parser *P, const json_t *obj, const char *key, poise_point *pt,
                       poise_error *err) {
    const json_t *v = json_object_get(obj, key);
    memset(pt, 0, sizeof *pt);
    if (json_is_string(v)) {
        poise_error e;
        if (poise_edit_point_from_name(json_string_value(v), P->ctx, pt, &e))
            return fail_at(P, obj, key, err, e.message);
        return 0;
    }
    if (json_is_array(v)) {
        pt->kind = POISE_POINT_FIXED;
        return poise_jr_vec3(P->doc, obj, key, 1, &pt->fixed, err);
    }
    return poise_jdoc_fail(P->doc, poise_jdoc_value_at(P->doc, obj, key), err,
                           "'%s' must be [x, y, z] (metres) or a joint name", key);
}

static int parse_ease(const parser *P, const json_t *obj, const char *key, poise_ease *out,
                      poise_error *err) {
    const char *s = NULL;
    if (poise_jr_string(P->doc, obj, key, 0, &s, err)) return -1;
    if (!s) return 0;
    int e = poise_ease_from_name(s);
    if (e < 0)
        return poise_jdoc_fail(P->doc, poise_jdoc_value_at(P->doc, obj, key), err,
                               "unknown ease '%s' (expected ease-in-out, linear, ease-in, "
                               "ease-out or hold)",
                               s);
    *out = (poise_ease)e;
    return 0;
}

/* A curve: a number (constant) or an array of keys. */
static int parse_curve(const parser *P, const json_t *obj, const char *key, poise_curve *c,
                       poise_error *err) {
    const json_t *v = json_object_get(obj, key);
    if (!v) {
        poise_curve_constant(c, 1);
        return 0;
    }
    if (json_is_number(v)) {
        poise_curve_constant(c, json_number_value(v));
        return 0;
    }
    if (!json_is_array(v) || json_array_size(v) == 0)
        return poise_jdoc_fail(P->doc, poise_jdoc_value_at(P->doc, obj, key), err,
                               "'%s' must be a number or a non-empty array of keys "
                               "{\"at\", \"value\", \"ease\"}",
                               key);
    if (json_array_size(v) > POISE_CURVE_MAX_KEYS)
        return poise_jdoc_fail(P->doc, poise_jdoc_value_at(P->doc, obj, key), err,
                               "'%s': at most %d keys", key, POISE_CURVE_MAX_KEYS);
    memset(c, 0, sizeof *c);
    static const char *const allowed[] = {"at", "value", "ease", NULL};
    for (size_t i = 0; i < json_array_size(v); i++) {
        const json_t *k = json_array_get(v, i);
        if (poise_jr_keys(P->doc, k, "intensity key", allowed, err)) return -1;
        poise_curve_key *K = &c->key[c->nkeys];
        K->ease = POISE_EASE_IN_OUT;
        if (poise_jr_number(P->doc, k, "at", 1, -1e9, 1e9, &K->at, err) ||
            poise_jr_number(P->doc, k, "value", 1, -1e9, 1e9, &K->value, err) ||
            parse_ease(P, k, "ease", &K->ease, err))
            return -1;
        K->at *= P->scale;
        if (c->nkeys > 0 && !(K->at > c->key[c->nkeys - 1].at))
            return poise_jdoc_fail(P->doc, poise_jdoc_value_at(P->doc, k, "at"), err,
                                   "intensity keys out of order: key %zu at %g is not after key "
                                   "%zu at %g",
                                   i + 1, K->at / P->scale, i, c->key[c->nkeys - 1].at / P->scale);
        c->nkeys++;
    }
    return 0;
}

static int parse_window(const parser *P, const json_t *obj, poise_window *w, poise_error *err) {
    double fr[2];
    if (poise_jr_numbers(P->doc, obj, "frames", 1, 2, fr, err)) return -1;
    if (!(fr[1] >= fr[0]))
        return poise_jdoc_fail(P->doc, poise_jdoc_value_at(P->doc, obj, "frames"), err,
                               "'frames': last %g is before first %g", fr[1], fr[0]);
    w->first = fr[0] * P->scale, w->last = fr[1] * P->scale;
    w->blend_in = w->blend_out = 0;
    w->ease = POISE_EASE_IN_OUT;
    if (poise_jr_number(P->doc, obj, "blend_in", 0, 0, 1e9, &w->blend_in, err) ||
        poise_jr_number(P->doc, obj, "blend_out", 0, 0, 1e9, &w->blend_out, err) ||
        parse_ease(P, obj, "ease", &w->ease, err))
        return -1;
    w->blend_in *= P->scale, w->blend_out *= P->scale;
    return 0;
}

/* Low-level parameters: shape-vector names plus state names. */
static int parse_params(const parser *P, const json_t *obj, poise_shape_vector *vec,
                        poise_error *err) {
    memset(vec, 0, sizeof *vec);
    for (int s = 0; s < POISE_SHAPE_STATE_COUNT; s++)
        vec->states[s] = -1;
    if (!json_is_object(obj))
        return fail_at(P, obj, NULL, err, "'params' must be an object of parameter values");
    const char *key;
    const json_t *v;
    json_object_foreach((json_t *)obj, key, v) {
        int p = poise_shape_param_from_name(key);
        poise_jpos at = poise_jdoc_key_at(P->doc, obj, key);
        if (p >= 0) {
            if (!json_is_number(v) || !isfinite(json_number_value(v)))
                return poise_jdoc_fail(P->doc, at, err, "'%s' must be a number", key);
            vec->v[p] = json_number_value(v);
            continue;
        }
        int st = -1;
        for (int s = 0; s < POISE_SHAPE_STATE_COUNT; s++)
            if (!strcmp(key, poise_shape_state_name(s))) st = s;
        if (st == POISE_ST_SAGITTAL_CLASS || st == POISE_ST_CORONAL_CLASS) {
            int c = json_is_string(v) ? poise_spine_class_from_name(json_string_value(v)) : -1;
            if (c < 0)
                return poise_jdoc_fail(P->doc, at, err,
                                       "'%s' must be straight, large-s, large-c, small-s or "
                                       "small-c",
                                       key);
            vec->states[st] = c;
        } else if (st == POISE_ST_COLLAR_Y || st == POISE_ST_COLLAR_Z) {
            int c = json_is_string(v) ? poise_collar_state_from_name(json_string_value(v)) : -1;
            if (c < 0)
                return poise_jdoc_fail(P->doc, at, err, "'%s' must be aligned or opposed", key);
            vec->states[st] = c;
        } else if (st == POISE_ST_GAZE_OBJECT) {
            if (!json_is_boolean(v))
                return poise_jdoc_fail(P->doc, at, err, "'%s' must be true or false", key);
            vec->states[st] = json_is_true(v);
        } else
            return poise_jdoc_fail(P->doc, at, err,
                                   "unknown parameter '%s' (expected a shape parameter such as "
                                   "sagittal, pelvis_x, knee_l, shift_x, swivel_r, or a state: "
                                   "sagittal_class, coronal_class, collar_y_state, "
                                   "collar_z_state, gaze_object)",
                                   key);
    }
    return 0;
}

static int parse_layer(const parser *P, const json_t *L, poise_layer *out, poise_error *err) {
    static const char *const allowed[] = {"set", "params", "intensity", "object", NULL};
    if (poise_jr_keys(P->doc, L, "layer", allowed, err)) return -1;
    memset(out, 0, sizeof *out);
    const json_t *set = json_object_get(L, "set"), *params = json_object_get(L, "params");
    if (!!set == !!params)
        return fail_at(P, L, NULL, err, "a layer needs exactly one of 'set' or 'params'");
    if (set) {
        const char *name;
        if (poise_jr_string(P->doc, L, "set", 1, &name, err)) return -1;
        poise_error e;
        if (poise_edit_load_set(name, P->ctx ? P->ctx->set_dir : NULL, &out->set, &e))
            return fail_at(P, L, "set", err, e.message);
        out->kind = POISE_LAYER_SET;
    } else {
        out->kind = POISE_LAYER_PARAMS;
        if (parse_params(P, params, &out->params, err)) return -1;
    }
    if (parse_curve(P, L, "intensity", &out->intensity, err)) return -1;
    if (out->kind == POISE_LAYER_SET)
        for (int k = 0; k < out->intensity.nkeys; k++) {
            double v = out->intensity.key[k].value;
            if (v < out->set.min_intensity || v > out->set.max_intensity) {
                char msg[256];
                snprintf(msg, sizeof msg, "intensity %g outside the range [%g, %g] of set '%s'", v,
                         out->set.min_intensity, out->set.max_intensity, out->set.name);
                return fail_at(P, L, "intensity", err, msg);
            }
        }
    if (json_object_get(L, "object")) {
        out->has_object = 1;
        if (parse_point(P, L, "object", &out->object, err)) return -1;
    }
    return 0;
}

static int parse_side(const parser *P, const json_t *obj, int *side, poise_error *err) {
    const char *s;
    if (poise_jr_string(P->doc, obj, "hand", 1, &s, err)) return -1;
    if (!strcmp(s, "left") || !strcmp(s, "l"))
        *side = POISE_LEFT;
    else if (!strcmp(s, "right") || !strcmp(s, "r"))
        *side = POISE_RIGHT;
    else
        return poise_jdoc_fail(P->doc, poise_jdoc_value_at(P->doc, obj, "hand"), err,
                               "'hand' must be left or right");
    return 0;
}

static const json_t *array_member(const parser *P, const json_t *root, const char *key, int *bad,
                                  poise_error *err) {
    const json_t *a = json_object_get(root, key);
    *bad = 0;
    if (a && !json_is_array(a)) {
        *bad = 1;
        poise_jdoc_fail(P->doc, poise_jdoc_value_at(P->doc, root, key), err,
                        "'%s' must be an array", key);
        return NULL;
    }
    return a;
}

static int parse_root(const parser *P, const json_t *root, poise_edit *e, poise_error *err) {
    static const char *const allowed[] = {"unit",    "layers",     "reach",       "gaze",
                                          "balance", "exaggerate", "description", NULL};
    if (poise_jr_keys(P->doc, root, "edit", allowed, err)) return -1;
    int bad;
    const json_t *a;
    if ((a = array_member(P, root, "layers", &bad, err)) || bad) {
        if (bad) return -1;
        for (size_t i = 0; i < json_array_size(a); i++) {
            if (e->nlayers == POISE_EDIT_MAX_LAYERS)
                return fail_at(P, json_array_get(a, i), NULL, err, "too many layers");
            if (parse_layer(P, json_array_get(a, i), &e->layer[e->nlayers++], err)) return -1;
        }
    }
    if ((a = array_member(P, root, "balance", &bad, err)) || bad) {
        if (bad) return -1;
        static const char *const ok[] = {"shift", "intensity", NULL};
        for (size_t i = 0; i < json_array_size(a); i++) {
            const json_t *b = json_array_get(a, i);
            if (poise_jr_keys(P->doc, b, "balance shift", ok, err)) return -1;
            if (e->nlayers == POISE_EDIT_MAX_LAYERS)
                return fail_at(P, b, NULL, err, "too many layers and balance shifts");
            poise_layer *L = &e->layer[e->nlayers];
            memset(L, 0, sizeof *L);
            L->kind = POISE_LAYER_PARAMS;
            for (int s = 0; s < POISE_SHAPE_STATE_COUNT; s++)
                L->params.states[s] = -1;
            double sh[2];
            if (poise_jr_numbers(P->doc, b, "shift", 1, 2, sh, err) ||
                parse_curve(P, b, "intensity", &L->intensity, err))
                return -1;
            L->params.v[POISE_SP_SHIFT_X] = sh[0];
            L->params.v[POISE_SP_SHIFT_Z] = sh[1];
            e->nlayers++;
        }
    }
    if ((a = array_member(P, root, "reach", &bad, err)) || bad) {
        if (bad) return -1;
        static const char *const ok[] = {"hand",      "target", "offset", "frames", "blend_in",
                                         "blend_out", "ease",   "swivel", NULL};
        for (size_t i = 0; i < json_array_size(a); i++) {
            const json_t *r = json_array_get(a, i);
            if (poise_jr_keys(P->doc, r, "reach", ok, err)) return -1;
            if (e->nreach == POISE_EDIT_MAX_REACH)
                return fail_at(P, r, NULL, err, "too many reaches");
            poise_reach_edit *R = &e->reach[e->nreach++];
            memset(R, 0, sizeof *R);
            if (parse_side(P, r, &R->side, err) || parse_point(P, r, "target", &R->target, err) ||
                poise_jr_vec3(P->doc, r, "offset", 0, &R->target.offset, err) ||
                parse_window(P, r, &R->window, err) ||
                poise_jr_number(P->doc, r, "swivel", 0, -3.2, 3.2, &R->swivel, err))
                return -1;
        }
    }
    if ((a = array_member(P, root, "gaze", &bad, err)) || bad) {
        if (bad) return -1;
        static const char *const ok[] = {"target",    "offset", "frames", "blend_in",
                                         "blend_out", "ease",   "weight", NULL};
        for (size_t i = 0; i < json_array_size(a); i++) {
            const json_t *g = json_array_get(a, i);
            if (poise_jr_keys(P->doc, g, "gaze", ok, err)) return -1;
            if (e->ngaze == POISE_EDIT_MAX_GAZE) return fail_at(P, g, NULL, err, "too many gazes");
            poise_gaze_edit *G = &e->gaze[e->ngaze++];
            memset(G, 0, sizeof *G);
            G->weight = 1;
            if (parse_point(P, g, "target", &G->target, err) ||
                poise_jr_vec3(P->doc, g, "offset", 0, &G->target.offset, err) ||
                parse_window(P, g, &G->window, err) ||
                poise_jr_number(P->doc, g, "weight", 0, 0, 1, &G->weight, err))
                return -1;
        }
    }
    const json_t *x = json_object_get(root, "exaggerate");
    if (x) {
        static const char *const ok[] = {"k", "about", NULL};
        if (poise_jr_keys(P->doc, x, "exaggerate", ok, err) ||
            poise_jr_number(P->doc, x, "k", 1, -5, 5, &e->exaggerate, err))
            return -1;
        const char *about = NULL;
        if (poise_jr_string(P->doc, x, "about", 0, &about, err)) return -1;
        if (about && strcmp(about, "neutral") && strcmp(about, "mean"))
            return poise_jdoc_fail(P->doc, poise_jdoc_value_at(P->doc, x, "about"), err,
                                   "'about' must be neutral or mean");
        e->about_mean = about && !strcmp(about, "mean");
    }
    return 0;
}

int poise_edit_parse(const char *text, size_t len, const char *name, const poise_edit_context *ctx,
                     poise_edit *edit, poise_error *err) {
    poise_edit_init(edit);
    poise_jdoc doc;
    if (poise_jdoc_parse(text, len, name, &doc, err)) return -1;
    parser P = {&doc, ctx, 1.0};
    int status = 0;
    const char *unit = NULL;
    if (!json_is_object(doc.root))
        status = poise_jdoc_fail(&doc, poise_jdoc_at(&doc, doc.root), err,
                                 "an edit file is a JSON object");
    else if (poise_jr_string(&doc, doc.root, "unit", 0, &unit, err))
        status = -1;
    else if (unit && strcmp(unit, "frames") && strcmp(unit, "seconds"))
        status = poise_jdoc_fail(&doc, poise_jdoc_value_at(&doc, doc.root, "unit"), err,
                                 "'unit' must be frames or seconds");
    else if (unit && !strcmp(unit, "seconds") && !(ctx && ctx->frame_time > 0))
        status = poise_jdoc_fail(&doc, poise_jdoc_value_at(&doc, doc.root, "unit"), err,
                                 "'unit': seconds need the clip's frame time");
    if (!status) {
        if (unit && !strcmp(unit, "seconds")) P.scale = 1.0 / ctx->frame_time;
        status = parse_root(&P, doc.root, edit, err);
    }
    poise_jdoc_free(&doc);
    if (status) poise_edit_init(edit);
    return status;
}

int poise_edit_load(const char *path, const poise_edit_context *ctx, poise_edit *edit,
                    poise_error *err) {
    char *buf;
    size_t len;
    if (poise_text_file_read(path, 0, &buf, &len, err)) return -1;
    int status = poise_edit_parse(buf, len, path, ctx, edit, err);
    free(buf);
    return status;
}
