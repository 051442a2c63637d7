/* Helpers shared by the subcommands: error reporting and argument parsing. */
#ifndef POISE_TOOLS_CLI_H
#define POISE_TOOLS_CLI_H

#include "poise/error.h"

/* Prints "poise: error: <message>" on stderr and returns 1 (the exit code). */
int cli_fail(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;
/* Same, with an error record's message. */
int cli_fail_err(const poise_error *err);
/* Prints "poise: warning: <message>" on stderr. */
void cli_warn(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;
/* For commands that work long before they write: 0 if a file can be written at
 * each non-NULL paths[i] (poise_atomic_probe), else prints the first one's
 * error and returns 1, so a bad output path fails before the work. */
int cli_check_outputs(const char *const *paths, int n);
/* Parses a frame range "A:B" (0-based, inclusive, A <= B; each end up to 9
 * digits, no sign or space). open_ends: "A:" and
 * ":B" leave that end open (-1). single: "A" alone is the one frame A:A. 0 on
 * success; else prints "<what> '<s>': <why>" and returns 1. */
int cli_parse_frame_range(const char *what, const char *s, int open_ends, int single, long *first,
                          long *last);
/* Seconds on the monotonic clock (for elapsed times in progress and reports). */
double cli_now_s(void);
/* True if s is "-h" or "--help". */
int cli_is_help(const char *s);
/* Parses a finite double; 0 on success, else prints an error naming the option. */
int cli_parse_double(const char *opt, const char *s, double *out);
/* Parses "x,y,z" (metres); 0 on success, else prints an error naming the option. */
int cli_parse_vec3(const char *opt, const char *s, double out[3]);
/* Parses an integer in [lo, hi]. */
int cli_parse_int(const char *opt, const char *s, long lo, long hi, long *out);

#endif
