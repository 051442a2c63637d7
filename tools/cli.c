#define _POSIX_C_SOURCE 200809L /* clock_gettime */
#include "cli.h"

#include "poise/atomic_file.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

int cli_fail(const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    fputs("poise: error: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    return 1;
}

int cli_fail_err(const poise_error *err) {
    return cli_fail("%s", err->message);
}

void cli_warn(const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    fputs("poise: warning: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
}

int cli_is_help(const char *s) {
    return !strcmp(s, "-h") || !strcmp(s, "--help");
}

int cli_parse_double(const char *opt, const char *s, double *out) {
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end || errno || !isfinite(v)) {
        cli_fail("%s: expected a number, got '%s'", opt, s);
        return -1;
    }
    *out = v;
    return 0;
}

int cli_parse_vec3(const char *opt, const char *s, double out[3]) {
    const char *p = s;
    for (int i = 0; i < 3; i++) {
        char *end;
        errno = 0;
        out[i] = strtod(p, &end);
        if (end == p || errno || !isfinite(out[i]) || (i < 2 && *end != ',') || (i == 2 && *end)) {
            cli_fail("%s: expected x,y,z in metres (three numbers), got '%s'", opt, s);
            return -1;
        }
        p = end + 1;
    }
    return 0;
}

int cli_parse_int(const char *opt, const char *s, long lo, long hi, long *out) {
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || *end || errno || v < lo || v > hi) {
        cli_fail("%s: expected an integer in [%ld, %ld], got '%s'", opt, lo, hi, s);
        return -1;
    }
    *out = v;
    return 0;
}

int cli_check_outputs(const char *const *paths, int n) {
    for (int i = 0; i < n; i++) {
        poise_error err;
        if (paths[i] && poise_atomic_probe(paths[i], &err)) return cli_fail_err(&err);
    }
    return 0;
}

/* One end of a frame range, s[0..n): "" -> -1, else a non-negative integer
 * (at most 9 digits: frame counts fit an int). */
static int parse_range_end(const char *s, size_t n, long *out) {
    *out = -1;
    if (n == 0) return 0;
    if (n > 9) return -1;
    long v = 0;
    for (size_t i = 0; i < n; i++) {
        if (s[i] < '0' || s[i] > '9') return -1;
        v = 10 * v + (s[i] - '0');
    }
    *out = v;
    return 0;
}

int cli_parse_frame_range(const char *what, const char *s, int open_ends, int single, long *first,
                          long *last) {
    const char *colon = strchr(s, ':');
    const char *forms = open_ends ? "A:B, A: or :B" : single ? "A:B or A" : "A:B";
    if ((!colon && !single) || (colon && strchr(colon + 1, ':')))
        return cli_fail("%s '%s': expected %s (0-based, inclusive frame numbers)", what, s, forms);
    size_t n1 = colon ? (size_t)(colon - s) : strlen(s);
    const char *b = colon ? colon + 1 : s;
    if (parse_range_end(s, n1, first) || parse_range_end(b, strlen(b), last))
        return cli_fail("%s '%s': frame numbers must be non-negative integers (at most 9 "
                        "digits)",
                        what, s);
    if (!open_ends && (*first < 0 || *last < 0))
        return cli_fail("%s '%s': expected %s (both ends given)", what, s, forms);
    if (*first >= 0 && *last >= 0 && *first > *last)
        return cli_fail("%s '%s': first frame %ld is after last frame %ld", what, s, *first, *last);
    return 0;
}

double cli_now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
