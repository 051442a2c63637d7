#define _POSIX_C_SOURCE 200809L
/* JSON with positions: jansson parses, a second pass over the same (valid) text
 * records where every member and element starts. */
#include "poise/json_loc.h"
#include "poise/text_file.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct scanner {
    const char *s;
    size_t len, i;
    int line, col;
    poise_jdoc *doc;
    int failed; /* out of memory */
} scanner;

static void advance(scanner *sc) {
    if (sc->i >= sc->len) return;
    if (sc->s[sc->i] == '\n') {
        sc->line++;
        sc->col = 1;
    } else {
        sc->col++;
    }
    sc->i++;
}

static void skip_ws(scanner *sc) {
    while (sc->i < sc->len) {
        char c = sc->s[sc->i];
        if (c != ' ' && c != '\t' && c != '\n' && c != '\r') break;
        advance(sc);
    }
}

static poise_jpos here(const scanner *sc) {
    poise_jpos p = {sc->line, sc->col};
    return p;
}

static void skip_string(scanner *sc) {
    advance(sc); /* opening quote */
    while (sc->i < sc->len && sc->s[sc->i] != '"') {
        if (sc->s[sc->i] == '\\') advance(sc);
        advance(sc);
    }
    advance(sc); /* closing quote */
}

static void skip_scalar(scanner *sc) {
    while (sc->i < sc->len) {
        char c = sc->s[sc->i];
        if (c == ',' || c == '}' || c == ']' || c == ' ' || c == '\t' || c == '\n' || c == '\r')
            break;
        advance(sc);
    }
}

static void scan_value(scanner *sc, const json_t *v);

/* Adds a container record; returns its index or -1. */
static int add_container(scanner *sc, const json_t *v, poise_jpos at, int n) {
    poise_jdoc *d = sc->doc;
    poise_jloc_container *c = realloc(d->containers, sizeof *c * (size_t)(d->ncontainers + 1));
    if (!c) return sc->failed = 1, -1;
    d->containers = c;
    poise_jloc_container *e = &c[d->ncontainers];
    memset(e, 0, sizeof *e);
    e->value = v, e->at = at, e->n = n;
    if (n > 0) {
        e->key = calloc((size_t)n, sizeof *e->key);
        e->val = calloc((size_t)n, sizeof *e->val);
        if (!e->key || !e->val) {
            free(e->key), free(e->val);
            return sc->failed = 1, -1;
        }
    }
    return d->ncontainers++;
}

static void scan_object(scanner *sc, const json_t *obj) {
    int n = (int)json_object_size(obj);
    int idx = add_container(sc, obj, here(sc), n);
    advance(sc); /* '{' */
    void *it = json_object_iter((json_t *)obj);
    for (int k = 0; k < n && it; k++, it = json_object_iter_next((json_t *)obj, it)) {
        skip_ws(sc);
        poise_jpos kp = here(sc);
        skip_string(sc);
        skip_ws(sc);
        advance(sc); /* ':' */
        skip_ws(sc);
        poise_jpos vp = here(sc);
        if (idx >= 0) {
            sc->doc->containers[idx].key[k] = kp;
            sc->doc->containers[idx].val[k] = vp;
        }
        scan_value(sc, json_object_iter_value(it));
        /* the container array may have moved: re-fetch through idx above */
        skip_ws(sc);
        if (sc->i < sc->len && sc->s[sc->i] == ',') advance(sc);
    }
    skip_ws(sc);
    advance(sc); /* '}' */
}

static void scan_array(scanner *sc, const json_t *arr) {
    int n = (int)json_array_size(arr);
    int idx = add_container(sc, arr, here(sc), n);
    advance(sc); /* '[' */
    for (int k = 0; k < n; k++) {
        skip_ws(sc);
        if (idx >= 0) sc->doc->containers[idx].key[k] = sc->doc->containers[idx].val[k] = here(sc);
        scan_value(sc, json_array_get(arr, (size_t)k));
        skip_ws(sc);
        if (sc->i < sc->len && sc->s[sc->i] == ',') advance(sc);
    }
    skip_ws(sc);
    advance(sc); /* ']' */
}

static void scan_value(scanner *sc, const json_t *v) {
    skip_ws(sc);
    if (sc->i >= sc->len) return;
    if (json_is_object(v))
        scan_object(sc, v);
    else if (json_is_array(v))
        scan_array(sc, v);
    else if (json_is_string(v))
        skip_string(sc);
    else
        skip_scalar(sc);
}

int poise_jdoc_parse(const char *text, size_t len, const char *name, poise_jdoc *doc,
                     poise_error *err) {
    memset(doc, 0, sizeof *doc);
    json_error_t je;
    doc->root = json_loadb(text, len, JSON_REJECT_DUPLICATES, &je);
    if (!doc->root) return poise_error_set(err, "%s:%d:%d: %s", name, je.line, je.column, je.text);
    doc->name = strdup(name);
    scanner sc = {text, len, 0, 1, 1, doc, 0};
    scan_value(&sc, doc->root);
    if (!doc->name || sc.failed) {
        poise_jdoc_free(doc);
        return poise_error_set(err, "%s: out of memory", name);
    }
    return 0;
}

int poise_jdoc_load(const char *path, poise_jdoc *doc, poise_error *err) {
    memset(doc, 0, sizeof *doc);
    char *buf;
    size_t len;
    if (poise_text_file_read(path, 0, &buf, &len, err)) return -1;
    int rc = poise_jdoc_parse(buf, len, path, doc, err);
    free(buf);
    return rc;
}

void poise_jdoc_free(poise_jdoc *doc) {
    for (int i = 0; i < doc->ncontainers; i++) {
        free(doc->containers[i].key);
        free(doc->containers[i].val);
    }
    free(doc->containers);
    free(doc->name);
    json_decref(doc->root);
    memset(doc, 0, sizeof *doc);
}

static const poise_jloc_container *find(const poise_jdoc *doc, const json_t *v) {
    for (int i = 0; i < doc->ncontainers; i++)
        if (doc->containers[i].value == v) return &doc->containers[i];
    return NULL;
}

poise_jpos poise_jdoc_at(const poise_jdoc *doc, const json_t *container) {
    const poise_jloc_container *c = find(doc, container);
    poise_jpos none = {0, 0};
    return c ? c->at : none;
}

static int member_index(const json_t *obj, const char *key) {
    int k = 0;
    for (void *it = json_object_iter((json_t *)obj); it;
         it = json_object_iter_next((json_t *)obj, it), k++)
        if (!strcmp(json_object_iter_key(it), key)) return k;
    return -1;
}

poise_jpos poise_jdoc_key_at(const poise_jdoc *doc, const json_t *obj, const char *key) {
    const poise_jloc_container *c = find(doc, obj);
    int k = member_index(obj, key);
    if (!c || k < 0 || k >= c->n) return poise_jdoc_at(doc, obj);
    return c->key[k];
}

poise_jpos poise_jdoc_value_at(const poise_jdoc *doc, const json_t *obj, const char *key) {
    const poise_jloc_container *c = find(doc, obj);
    int k = member_index(obj, key);
    if (!c || k < 0 || k >= c->n) return poise_jdoc_at(doc, obj);
    return c->val[k];
}

poise_jpos poise_jdoc_index_at(const poise_jdoc *doc, const json_t *arr, size_t index) {
    const poise_jloc_container *c = find(doc, arr);
    if (!c || index >= (size_t)c->n) return poise_jdoc_at(doc, arr);
    return c->val[index];
}

int poise_jdoc_fail(const poise_jdoc *doc, poise_jpos at, poise_error *err, const char *fmt, ...) {
    if (!err) return -1;
    char msg[POISE_ERROR_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return poise_error_set(err, "%s:%d:%d: %s", doc->name ? doc->name : "?", at.line, at.col, msg);
}

/* ---- checked readers ---- */

static const char *type_name(const json_t *v) {
    switch (json_typeof(v)) {
    case JSON_OBJECT:
        return "an object";
    case JSON_ARRAY:
        return "an array";
    case JSON_STRING:
        return "a string";
    case JSON_INTEGER:
    case JSON_REAL:
        return "a number";
    case JSON_TRUE:
    case JSON_FALSE:
        return "a boolean";
    default:
        return "null";
    }
}

int poise_jr_keys(const poise_jdoc *doc, const json_t *obj, const char *what,
                  const char *const *allowed, poise_error *err) {
    if (!json_is_object(obj))
        return poise_jdoc_fail(doc, poise_jdoc_at(doc, obj), err, "%s must be an object", what);
    const char *key;
    json_t *v;
    json_object_foreach((json_t *)obj, key, v) {
        int ok = 0;
        for (const char *const *a = allowed; *a; a++)
            if (!strcmp(*a, key)) ok = 1;
        if (ok) continue;
        char list[512] = "";
        size_t used = 0;
        for (const char *const *a = allowed; *a && used < sizeof list - 64; a++)
            used += (size_t)snprintf(list + used, sizeof list - used, "%s%s",
                                     a == allowed ? "" : ", ", *a);
        return poise_jdoc_fail(doc, poise_jdoc_key_at(doc, obj, key), err,
                               "unknown key '%s' in %s (expected one of: %s)", key, what, list);
    }
    return 0;
}

/* Looks up a member; 1 = present, 0 = missing and optional, -1 = error. */
static int member(const poise_jdoc *doc, const json_t *obj, const char *key, int required,
                  json_t **v, poise_error *err) {
    *v = json_object_get(obj, key);
    if (*v) return 1;
    if (!required) return 0;
    return poise_jdoc_fail(doc, poise_jdoc_at(doc, obj), err, "missing key '%s'", key);
}

int poise_jr_number(const poise_jdoc *doc, const json_t *obj, const char *key, int required,
                    double lo, double hi, double *out, poise_error *err) {
    json_t *v;
    int r = member(doc, obj, key, required, &v, err);
    if (r <= 0) return r;
    poise_jpos at = poise_jdoc_value_at(doc, obj, key);
    if (!json_is_number(v))
        return poise_jdoc_fail(doc, at, err, "'%s' must be a number, not %s", key, type_name(v));
    double x = json_number_value(v);
    if (!(x >= lo && x <= hi))
        return poise_jdoc_fail(doc, at, err, "'%s' = %g is out of range [%g, %g]", key, x, lo, hi);
    *out = x;
    return 0;
}

int poise_jr_int(const poise_jdoc *doc, const json_t *obj, const char *key, int required, long lo,
                 long hi, long *out, poise_error *err) {
    json_t *v;
    int r = member(doc, obj, key, required, &v, err);
    if (r <= 0) return r;
    poise_jpos at = poise_jdoc_value_at(doc, obj, key);
    double x = json_is_number(v) ? json_number_value(v) : NAN;
    if (!json_is_number(v) || x != floor(x))
        return poise_jdoc_fail(doc, at, err, "'%s' must be an integer, not %s", key,
                               json_is_number(v) ? "a fraction" : type_name(v));
    if (!(x >= (double)lo && x <= (double)hi))
        return poise_jdoc_fail(doc, at, err, "'%s' = %.0f is out of range [%ld, %ld]", key, x, lo,
                               hi);
    *out = (long)x;
    return 0;
}

int poise_jr_bool(const poise_jdoc *doc, const json_t *obj, const char *key, int required, int *out,
                  poise_error *err) {
    json_t *v;
    int r = member(doc, obj, key, required, &v, err);
    if (r <= 0) return r;
    if (!json_is_boolean(v))
        return poise_jdoc_fail(doc, poise_jdoc_value_at(doc, obj, key), err,
                               "'%s' must be true or false, not %s", key, type_name(v));
    *out = json_is_true(v);
    return 0;
}

int poise_jr_string(const poise_jdoc *doc, const json_t *obj, const char *key, int required,
                    const char **out, poise_error *err) {
    json_t *v;
    int r = member(doc, obj, key, required, &v, err);
    if (r <= 0) return r;
    if (!json_is_string(v))
        return poise_jdoc_fail(doc, poise_jdoc_value_at(doc, obj, key), err,
                               "'%s' must be a string, not %s", key, type_name(v));
    *out = json_string_value(v);
    return 0;
}

int poise_jr_numbers(const poise_jdoc *doc, const json_t *obj, const char *key, int required, int n,
                     double *out, poise_error *err) {
    json_t *v;
    int r = member(doc, obj, key, required, &v, err);
    if (r <= 0) return r;
    poise_jpos at = poise_jdoc_value_at(doc, obj, key);
    if (!json_is_array(v) || (int)json_array_size(v) != n)
        return poise_jdoc_fail(doc, at, err, "'%s' must be an array of %d numbers", key, n);
    for (int i = 0; i < n; i++) {
        json_t *e = json_array_get(v, (size_t)i);
        if (!json_is_number(e) || !isfinite(json_number_value(e)))
            return poise_jdoc_fail(doc, poise_jdoc_index_at(doc, v, (size_t)i), err,
                                   "'%s'[%d] must be a number, not %s", key, i, type_name(e));
    }
    for (int i = 0; i < n; i++)
        out[i] = json_number_value(json_array_get(v, (size_t)i));
    return 0;
}

int poise_jr_vec3(const poise_jdoc *doc, const json_t *obj, const char *key, int required,
                  poise_vec3 *out, poise_error *err) {
    double a[3] = {out->x, out->y, out->z};
    if (poise_jr_numbers(doc, obj, key, required, 3, a, err)) return -1;
    *out = poise_v3(a[0], a[1], a[2]);
    return 0;
}

int poise_jr_object(const poise_jdoc *doc, const json_t *obj, const char *key, int required,
                    const json_t **out, poise_error *err) {
    json_t *v;
    *out = NULL;
    int r = member(doc, obj, key, required, &v, err);
    if (r <= 0) return r;
    if (!json_is_object(v))
        return poise_jdoc_fail(doc, poise_jdoc_value_at(doc, obj, key), err,
                               "'%s' must be an object, not %s", key, type_name(v));
    *out = v;
    return 0;
}
