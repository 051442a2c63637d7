/* Helpers shared by the JSON-file fuzz harnesses (header-only, one harness per
 * executable). Every harness checks the same error contract on failure: the
 * message names the input (starts with the name passed to the parser) and says
 * something; anything else aborts so libFuzzer records the input.
 *
 * Not checked: "one line". Every parser echoes unknown keys and names verbatim,
 * so a JSON key "a\nb" puts a newline into the message (found by these fuzzers
 * on their first runs, docs/hardening.md; tests/fuzz/regressions/<parser>/
 * fuzz-newline-*.json). The fix belongs in poise_error_set (core/error.c), which
 * every message passes through; until then the check would stop every run on
 * that one finding. */
#ifndef POISE_FUZZ_UTIL_H
#define POISE_FUZZ_UTIL_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "poise/error.h"

/* NUL-terminated copy of the input, for parsers that take C strings (an embedded
 * NUL then ends the text early, as it would for a file read into a string). */
static inline char *fuzz_cstr(const uint8_t *data, size_t size) {
    char *s = malloc(size + 1);
    if (!s) abort();
    memcpy(s, data, size);
    s[size] = '\0';
    return s;
}

static inline void fuzz_check_error(const poise_error *err, const char *name) {
    size_t n = strlen(name);
    if (strncmp(err->message, name, n) != 0) abort(); /* must name the file */
    if (err->message[n] == '\0') abort();             /* and say something */
}

static inline int fuzz_finite3(double x, double y, double z) {
    return isfinite(x) && isfinite(y) && isfinite(z);
}

#endif
