/* Shape sets as JSON (the schema of docs/shape-sets.md): parsing with line and
 * column in every error, and writing. Built-ins use the same parser. */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "poise/shape_set.h"
#include "poise/text_file.h"

/* jansson keeps no positions for values, so semantic errors locate the key's
 * text: the first occurrence of "key" after the first occurrence of "after"
 * (NULL: from the start). Falls back to line 1, column 1. */
static void locate(const char *text, const char *after, const char *key, int *line, int *col) {
    const char *from = text;
    char pat[160];
    if (after) {
        snprintf(pat, sizeof pat, "\"%s\"", after);
        const char *a = strstr(text, pat);
        if (a) from = a;
    }
    snprintf(pat, sizeof pat, "\"%s\"", key);
    const char *hit = strstr(from, pat);
    if (!hit) hit = strstr(text, pat);
    *line = 1, *col = 1;
    if (!hit) return;
    for (const char *c = text; c < hit; c++) {
        if (*c == '\n')
            (*line)++, *col = 1;
        else
            (*col)++;
    }
}

typedef struct ctx {
    const char *text, *name;
    poise_error *err;
} ctx;

/* Error at the location of key (searched after `after`). Always -1. */
static int fail(ctx *c, const char *after, const char *key, const char *fmt, const char *a,
                const char *b) {
    int line, col;
    locate(c->text, after, key, &line, &col);
    char msg[600];
    snprintf(msg, sizeof msg, fmt, a ? a : "", b ? b : "");
    return poise_error_set(c->err, "%s:%d:%d: %s", c->name, line, col, msg);
}

static const char *const curve_names[] = {"linear", "ease-in", "ease-out", "smooth"};

static int state_value(int state, json_t *v) {
    if (state == POISE_ST_GAZE_OBJECT) return json_is_boolean(v) ? json_is_true(v) : -1;
    if (!json_is_string(v)) return -1;
    const char *s = json_string_value(v);
    switch (state) {
    case POISE_ST_SAGITTAL_CLASS:
    case POISE_ST_CORONAL_CLASS:
        return poise_spine_class_from_name(s);
    case POISE_ST_COLLAR_Y:
    case POISE_ST_COLLAR_Z:
        return poise_collar_state_from_name(s);
    case POISE_ST_DOMINANT:
        return !strcmp(s, "left") ? POISE_LEFT : !strcmp(s, "right") ? POISE_RIGHT : -1;
    default:
        return -1;
    }
}

static int state_id(const char *name) {
    for (int s = 0; s < POISE_SHAPE_STATE_COUNT; s++)
        if (!strcmp(poise_shape_state_name(s), name)) return s;
    return -1;
}

static const char *state_expect(int state) {
    switch (state) {
    case POISE_ST_SAGITTAL_CLASS:
    case POISE_ST_CORONAL_CLASS:
        return "straight, large-s, large-c, small-s or small-c";
    case POISE_ST_COLLAR_Y:
    case POISE_ST_COLLAR_Z:
        return "aligned or opposed";
    case POISE_ST_DOMINANT:
        return "left or right";
    default:
        return "true or false";
    }
}

static int num(json_t *v, double *out) {
    if (!json_is_number(v)) return -1;
    *out = json_number_value(v);
    return isfinite(*out) ? 0 : -1;
}

static int parse_obj(ctx *c, json_t *root, poise_shape_set *set) {
    static const char *const top[] = {
        "name",     "description",  "intensity", "states", "keys",    "curves", "directions",
        "switches", "anticipation", "object",    "figure", "$schema", "comment"};
    if (!json_is_object(root))
        return poise_error_set(c->err, "%s:1:1: a shape set is a JSON object", c->name);
    const char *key;
    json_t *v;
    json_object_foreach(root, key, v) {
        int known = 0;
        for (size_t i = 0; i < sizeof top / sizeof top[0]; i++)
            if (!strcmp(top[i], key)) known = 1;
        if (!known)
            return fail(
                c, NULL, key,
                "unknown field \"%s\" (expected name, description, intensity, states, keys, "
                "curves, directions, switches, anticipation, object, figure)%s",
                key, NULL);
    }
    memset(set, 0, sizeof *set);
    for (int s = 0; s < POISE_SHAPE_STATE_COUNT; s++)
        set->states[s] = -1;
    for (int p = 0; p < POISE_SHAPE_DIM; p++)
        set->curve[p].bias = 0.5;
    set->default_object = poise_v3(0, 1.2, 1.0);

    json_t *name = json_object_get(root, "name");
    if (!json_is_string(name) || !json_string_length(name) ||
        json_string_length(name) >= sizeof set->name)
        return fail(c, NULL, "name", "\"name\" must be a non-empty string of < 64 characters%s%s",
                    NULL, NULL);
    snprintf(set->name, sizeof set->name, "%s", json_string_value(name));
    json_t *desc = json_object_get(root, "description");
    if (desc) {
        if (!json_is_string(desc))
            return fail(c, NULL, "description", "\"description\" must be a string%s%s", NULL, NULL);
        snprintf(set->description, sizeof set->description, "%s", json_string_value(desc));
    }
    json_t *range = json_object_get(root, "intensity");
    if (!json_is_array(range) || json_array_size(range) != 2 ||
        num(json_array_get(range, 0), &set->min_intensity) ||
        num(json_array_get(range, 1), &set->max_intensity) ||
        !(set->min_intensity <= 0 && set->max_intensity >= 0 &&
          set->min_intensity < set->max_intensity))
        return fail(c, NULL, "intensity",
                    "\"intensity\" must be [min, max] with min <= 0 <= max, min < max%s%s", NULL,
                    NULL);

    json_t *states = json_object_get(root, "states");
    if (states) {
        if (!json_is_object(states))
            return fail(c, NULL, "states", "\"states\" must be an object%s%s", NULL, NULL);
        json_object_foreach(states, key, v) {
            int s = state_id(key);
            if (s < 0)
                return fail(c, "states", key,
                            "unknown state \"%s\" (expected sagittal_class, coronal_class, "
                            "collar_y_state, collar_z_state, dominant, gaze_object)%s",
                            key, NULL);
            int val = state_value(s, v);
            if (val < 0)
                return fail(c, "states", key, "state \"%s\": expected %s", key, state_expect(s));
            set->states[s] = val;
        }
    }

    json_t *keys = json_object_get(root, "keys");
    if (!json_is_array(keys) || json_array_size(keys) < 1 ||
        json_array_size(keys) > POISE_SHAPE_MAX_KEYS)
        return fail(c, NULL, "keys", "\"keys\" must be an array of 1 to 8 keyed shape vectors%s%s",
                    NULL, NULL);
    set->nkeys = (int)json_array_size(keys);
    for (int k = 0; k < set->nkeys; k++) {
        json_t *kv = json_array_get(keys, k);
        poise_shape_key *key_out = &set->keys[k];
        json_t *at = json_object_get(kv, "at"), *vals = json_object_get(kv, "values");
        if (!json_is_object(kv) || num(at, &key_out->at) || key_out->at == 0)
            return fail(c, "keys", "at", "each key needs \"at\": a non-zero intensity%s%s", NULL,
                        NULL);
        if (!json_is_object(vals))
            return fail(c, "keys", "values", "each key needs \"values\": an object%s%s", NULL,
                        NULL);
        json_object_foreach(kv, key, v) {
            if (strcmp(key, "at") && strcmp(key, "values"))
                return fail(c, "keys", key, "unknown key field \"%s\" (expected at, values)%s", key,
                            NULL);
        }
        json_object_foreach(vals, key, v) {
            int p = poise_shape_param_from_name(key);
            if (p < 0)
                return fail(c, "keys", key,
                            "unknown shape parameter \"%s\" (docs/shape-sets.md lists them)%s", key,
                            NULL);
            if (num(v, &key_out->value[p]))
                return fail(c, "keys", key, "\"%s\" must be a finite number%s", key, NULL);
            key_out->has[p] = 1;
        }
    }

    json_t *curves = json_object_get(root, "curves");
    if (curves) {
        if (!json_is_object(curves))
            return fail(c, NULL, "curves", "\"curves\" must be an object%s%s", NULL, NULL);
        json_object_foreach(curves, key, v) {
            int p = poise_shape_param_from_name(key);
            if (p < 0) return fail(c, "curves", key, "unknown shape parameter \"%s\"%s", key, NULL);
            if (!json_is_object(v))
                return fail(c, "curves", key, "curve \"%s\" must be an object%s", key, NULL);
            poise_shape_curve *cv = &set->curve[p];
            const char *k2;
            json_t *v2;
            json_object_foreach(v, k2, v2) {
                if (!strcmp(k2, "kind")) {
                    int kind = -1;
                    for (int i = 0; i < 4; i++)
                        if (json_is_string(v2) && !strcmp(json_string_value(v2), curve_names[i]))
                            kind = i;
                    if (kind < 0)
                        return fail(c, key, "kind",
                                    "curve kind: expected linear, ease-in, ease-out or smooth%s%s",
                                    NULL, NULL);
                    cv->kind = (poise_curve_kind)kind;
                } else if (!strcmp(k2, "onset")) {
                    if (num(v2, &cv->onset) || cv->onset < 0 || cv->onset >= 1)
                        return fail(c, key, "onset", "curve onset must lie in [0, 1)%s%s", NULL,
                                    NULL);
                } else if (!strcmp(k2, "bias")) {
                    if (num(v2, &cv->bias) || cv->bias <= 0 || cv->bias >= 1)
                        return fail(c, key, "bias",
                                    "curve bias must lie in (0, 1) (0.5 = none)%s%s", NULL, NULL);
                } else {
                    return fail(c, key, k2,
                                "unknown curve field \"%s\" (expected kind, onset, bias)%s", k2,
                                NULL);
                }
            }
        }
    }

    json_t *dirs = json_object_get(root, "directions");
    if (dirs) {
        if (!json_is_object(dirs))
            return fail(c, NULL, "directions", "\"directions\" must be an object%s%s", NULL, NULL);
        json_object_foreach(dirs, key, v) {
            int p = poise_shape_param_from_name(key);
            if (p < 0)
                return fail(c, "directions", key, "unknown shape parameter \"%s\"%s", key, NULL);
            int d = -1;
            for (int i = 0; i < POISE_DIR_COUNT; i++)
                if (json_is_string(v) && !strcmp(json_string_value(v), poise_shape_dir_name(i)))
                    d = i;
            if (d < 0)
                return fail(c, "directions", key,
                            "direction of \"%s\": expected none, x, z, -x, -z, abs-x, abs-z, "
                            "bearing or -bearing%s",
                            key, NULL);
            set->dir[p] = (poise_shape_dir)d;
            if (d != POISE_DIR_NONE) set->has_object = 1;
        }
    }

    json_t *sw = json_object_get(root, "switches");
    if (sw) {
        if (!json_is_array(sw) || json_array_size(sw) > POISE_SHAPE_MAX_SWITCHES)
            return fail(c, NULL, "switches",
                        "\"switches\" must be an array of at most 8 switches%s%s", NULL, NULL);
        set->nswitches = (int)json_array_size(sw);
        for (int k = 0; k < set->nswitches; k++) {
            json_t *s = json_array_get(sw, k);
            poise_shape_switch *o = &set->switches[k];
            json_t *st = json_object_get(s, "state");
            o->state = json_is_string(st) ? state_id(json_string_value(st)) : -1;
            if (o->state < 0)
                return fail(c, "switches", "state",
                            "switch: \"state\" must name a state (e.g. sagittal_class)%s%s", NULL,
                            NULL);
            if (num(json_object_get(s, "at"), &o->at))
                return fail(c, "switches", "at", "switch: \"at\" must be a number%s%s", NULL, NULL);
            o->below = state_value(o->state, json_object_get(s, "below"));
            o->above = state_value(o->state, json_object_get(s, "above"));
            if (o->below < 0 || o->above < 0)
                return fail(c, "switches", o->below < 0 ? "below" : "above",
                            "switch \"below\"/\"above\": expected %s%s", state_expect(o->state),
                            NULL);
            const char *k2;
            json_t *v2;
            json_object_foreach(s, k2, v2) {
                if (strcmp(k2, "state") && strcmp(k2, "at") && strcmp(k2, "below") &&
                    strcmp(k2, "above"))
                    return fail(c, "switches", k2,
                                "unknown switch field \"%s\" (expected state, at, below, above)%s",
                                k2, NULL);
            }
        }
    }

    json_t *ant = json_object_get(root, "anticipation");
    if (ant && (num(ant, &set->anticipation) || set->anticipation < 0))
        return fail(c, NULL, "anticipation", "\"anticipation\" must be a number >= 0%s%s", NULL,
                    NULL);
    json_t *obj = json_object_get(root, "object");
    if (obj) {
        double a[3];
        if (!json_is_array(obj) || json_array_size(obj) != 3 ||
            num(json_array_get(obj, 0), &a[0]) || num(json_array_get(obj, 1), &a[1]) ||
            num(json_array_get(obj, 2), &a[2]))
            return fail(c, NULL, "object",
                        "\"object\" must be [x, y, z] (character frame, metres)%s%s", NULL, NULL);
        set->default_object = poise_v3(a[0], a[1], a[2]);
        set->has_object = 1;
    }
    json_t *fig = json_object_get(root, "figure");
    if (fig) {
        if (!json_is_array(fig) || json_array_size(fig) > POISE_SHAPE_MAX_FIGURE)
            return fail(c, NULL, "figure",
                        "\"figure\" must be an array of at most 8 intensities%s%s", NULL, NULL);
        set->nfigure = (int)json_array_size(fig);
        for (int k = 0; k < set->nfigure; k++)
            if (num(json_array_get(fig, k), &set->figure[k]))
                return fail(c, NULL, "figure", "\"figure\" entries must be numbers%s%s", NULL,
                            NULL);
    }
    /* Keys must lie inside the range (extrapolation covers the rest). */
    for (int k = 0; k < set->nkeys; k++) {
        double at = set->keys[k].at;
        if (at < set->min_intensity || at > set->max_intensity) {
            char b[64];
            snprintf(b, sizeof b, "%g", at);
            return fail(c, "keys", "at", "key at %s lies outside the intensity range%s", b, NULL);
        }
        /* two keys at one intensity make a zero-length segment (0/0 in the
         * interpolation: found by fuzz_shape_set) */
        for (int j = 0; j < k; j++)
            if (set->keys[j].at == at) {
                char b[64];
                snprintf(b, sizeof b, "%g", at);
                return fail(c, "keys", "at", "two keys at intensity %s (each key needs its own)%s",
                            b, NULL);
            }
    }
    return 0;
}

int poise_shape_set_parse(const char *text, const char *name, poise_shape_set *set,
                          poise_error *err) {
    json_error_t je;
    json_t *root = json_loads(text, JSON_REJECT_DUPLICATES, &je);
    if (!root) return poise_error_set(err, "%s:%d:%d: %s", name, je.line, je.column, je.text);
    ctx c = {text, name, err};
    poise_shape_set tmp;
    int rc = parse_obj(&c, root, &tmp);
    json_decref(root);
    if (!rc) *set = tmp;
    return rc;
}

int poise_shape_set_load(const char *path, poise_shape_set *set, poise_error *err) {
    char *buf;
    size_t len;
    if (poise_text_file_read(path, (size_t)64 << 20, &buf, &len, err)) return -1;
    int rc = poise_shape_set_parse(buf, path, set, err);
    free(buf);
    return rc;
}

char *poise_shape_set_to_json(const poise_shape_set *set) {
    json_t *o = json_object();
    json_object_set_new(o, "name", json_string(set->name));
    json_object_set_new(o, "description", json_string(set->description));
    json_object_set_new(o, "intensity", json_pack("[ff]", set->min_intensity, set->max_intensity));
    json_t *st = json_object();
    for (int s = 0; s < POISE_SHAPE_STATE_COUNT; s++) {
        if (set->states[s] < 0) continue;
        json_object_set_new(st, poise_shape_state_name(s),
                            s == POISE_ST_GAZE_OBJECT
                                ? json_boolean(set->states[s])
                                : json_string(poise_shape_state_value_name(s, set->states[s])));
    }
    json_object_set_new(o, "states", st);
    json_t *keys = json_array();
    for (int k = 0; k < set->nkeys; k++) {
        json_t *vals = json_object();
        for (int p = 0; p < POISE_SHAPE_DIM; p++)
            if (set->keys[k].has[p])
                json_object_set_new(vals, poise_shape_param_name(p),
                                    json_real(set->keys[k].value[p]));
        json_array_append_new(keys, json_pack("{s:f,s:o}", "at", set->keys[k].at, "values", vals));
    }
    json_object_set_new(o, "keys", keys);
    json_t *curves = json_object(), *dirs = json_object();
    for (int p = 0; p < POISE_SHAPE_DIM; p++) {
        const poise_shape_curve *cv = &set->curve[p];
        if (cv->kind != POISE_CURVE_LINEAR || cv->onset != 0 || (cv->bias != 0.5 && cv->bias != 0))
            json_object_set_new(curves, poise_shape_param_name(p),
                                json_pack("{s:s,s:f,s:f}", "kind", curve_names[cv->kind], "onset",
                                          cv->onset, "bias", cv->bias == 0 ? 0.5 : cv->bias));
        if (set->dir[p] != POISE_DIR_NONE)
            json_object_set_new(dirs, poise_shape_param_name(p),
                                json_string(poise_shape_dir_name(set->dir[p])));
    }
    json_object_set_new(o, "curves", curves);
    json_object_set_new(o, "directions", dirs);
    json_t *sw = json_array();
    for (int k = 0; k < set->nswitches; k++) {
        const poise_shape_switch *s = &set->switches[k];
        json_t *b = s->state == POISE_ST_GAZE_OBJECT
                        ? json_boolean(s->below)
                        : json_string(poise_shape_state_value_name(s->state, s->below));
        json_t *a = s->state == POISE_ST_GAZE_OBJECT
                        ? json_boolean(s->above)
                        : json_string(poise_shape_state_value_name(s->state, s->above));
        json_array_append_new(sw, json_pack("{s:s,s:f,s:o,s:o}", "state",
                                            poise_shape_state_name(s->state), "at", s->at, "below",
                                            b, "above", a));
    }
    json_object_set_new(o, "switches", sw);
    json_object_set_new(o, "anticipation", json_real(set->anticipation));
    if (set->has_object)
        json_object_set_new(o, "object",
                            json_pack("[fff]", set->default_object.x, set->default_object.y,
                                      set->default_object.z));
    if (set->nfigure) {
        json_t *fig = json_array();
        for (int k = 0; k < set->nfigure; k++)
            json_array_append_new(fig, json_real(set->figure[k]));
        json_object_set_new(o, "figure", fig);
    }
    char *s = json_dumps(o, JSON_INDENT(2) | JSON_PRESERVE_ORDER);
    json_decref(o);
    return s;
}
