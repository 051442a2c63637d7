/* JSON documents that remember where every value came from, so configuration
 * errors name the file, line and column (DESIGN.md: "line/column in every parse
 * error"), not only syntax errors but also unknown keys, wrong types and values
 * out of range found after parsing.
 *
 * jansson keeps no positions after parsing; this module parses with jansson
 * (JSON_REJECT_DUPLICATES, so object members map one to one onto the text) and
 * then scans the same text once, recording for every object member and array
 * element the line and column (both 1-based, columns in bytes) of its key and of
 * its value.
 *
 * The poise_jr_* readers below are the checked accessors every config parser in
 * data-synthetic uses: each returns 0 on success and, on failure, fills err with
 * "<file>:<line>:<col>: <what was expected>" and returns -1. */
#ifndef POISE_JSON_LOC_H
#define POISE_JSON_LOC_H

#include <jansson.h>
#include <stddef.h>

#include "poise/error.h"
#include "poise/math.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct poise_jpos {
    int line, col; /* 1-based; 0 when unknown */
} poise_jpos;

typedef struct poise_jloc_container {
    const json_t *value; /* an object or array of the document */
    poise_jpos at;       /* where it starts ('{' or '[') */
    int n;               /* children, in text order (= jansson iteration order) */
    poise_jpos *key;     /* key positions (objects; arrays: same as val) */
    poise_jpos *val;     /* value positions */
} poise_jloc_container;

typedef struct poise_jdoc {
    json_t *root; /* owned reference */
    char *name;   /* file name used in messages (owned) */
    int ncontainers;
    poise_jloc_container *containers; /* owned */
} poise_jdoc;

/* Reads and parses a file. On failure err is "<path>:<line>:<col>: <reason>" (or
 * names the file when it cannot be read). Free with poise_jdoc_free. */
int poise_jdoc_load(const char *path, poise_jdoc *doc, poise_error *err);
/* Same from memory; name is used in messages. */
int poise_jdoc_parse(const char *text, size_t len, const char *name, poise_jdoc *doc,
                     poise_error *err);
void poise_jdoc_free(poise_jdoc *doc);

/* Position of a container itself, of an object member's key or value, of an
 * array element. Unknown: {0, 0}. */
poise_jpos poise_jdoc_at(const poise_jdoc *doc, const json_t *container);
poise_jpos poise_jdoc_key_at(const poise_jdoc *doc, const json_t *object, const char *key);
poise_jpos poise_jdoc_value_at(const poise_jdoc *doc, const json_t *object, const char *key);
poise_jpos poise_jdoc_index_at(const poise_jdoc *doc, const json_t *array, size_t index);

/* Formats "<name>:<line>:<col>: <message>" into err; returns -1. */
int poise_jdoc_fail(const poise_jdoc *doc, poise_jpos at, poise_error *err, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* ---- checked readers ---- */

/* Fails at the first key of obj not in the NULL-terminated list `allowed`
 * ("unknown key 'fxx' in camera (expected one of: name, width, ...)"); `what`
 * names the object in the message. Fails if obj is not an object. */
int poise_jr_keys(const poise_jdoc *doc, const json_t *obj, const char *what,
                  const char *const *allowed, poise_error *err);
/* Member `key` of obj as a number in [lo, hi]. Missing: *out keeps its value when
 * !required, else fails ("missing key 'fx'"). Integers are accepted. */
int poise_jr_number(const poise_jdoc *doc, const json_t *obj, const char *key, int required,
                    double lo, double hi, double *out, poise_error *err);
/* Member as an integer in [lo, hi] (a real with an integral value is accepted). */
int poise_jr_int(const poise_jdoc *doc, const json_t *obj, const char *key, int required, long lo,
                 long hi, long *out, poise_error *err);
int poise_jr_bool(const poise_jdoc *doc, const json_t *obj, const char *key, int required, int *out,
                  poise_error *err);
/* Member as a string; *out points into the document (valid until it is freed). */
int poise_jr_string(const poise_jdoc *doc, const json_t *obj, const char *key, int required,
                    const char **out, poise_error *err);
/* Member as an array of exactly n numbers (finite). */
int poise_jr_numbers(const poise_jdoc *doc, const json_t *obj, const char *key, int required, int n,
                     double *out, poise_error *err);
int poise_jr_vec3(const poise_jdoc *doc, const json_t *obj, const char *key, int required,
                  poise_vec3 *out, poise_error *err);
/* Member as an object (or NULL when missing and !required). */
int poise_jr_object(const poise_jdoc *doc, const json_t *obj, const char *key, int required,
                    const json_t **out, poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
