/* Error records: how every fallible poise function reports failure.
 *
 * Convention (DESIGN.md): a function that can fail returns int, 0 on success and
 * non-zero on failure, and fills a caller-owned poise_error with one line a user
 * can act on: the file, the line or frame, and what was expected. The library
 * never prints and never exits; the CLI prints `poise: error: <message>`.
 * Passing err == NULL is allowed and discards the message. */
#ifndef POISE_ERROR_H
#define POISE_ERROR_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define POISE_ERROR_MAX 1024

typedef struct poise_error {
    char message[POISE_ERROR_MAX]; /* NUL-terminated, no trailing newline */
} poise_error;

/* Formats a message into err (printf-style); always returns -1 so that callers can
 * write `return poise_error_set(err, "...")`. Safe with err == NULL. */
int poise_error_set(poise_error *err, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Prepends "prefix: " to an existing message (to add file or frame context as an
 * error travels up). Returns -1. Safe with err == NULL. */
int poise_error_prefix(poise_error *err, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Clears the record (message becomes ""). */
void poise_error_clear(poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
