#include "poise/error.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* Messages are one line (the CLI prints "poise: error: <message>"): control
 * bytes that arrive from file contents quoted into a message become '?'. */
static void one_line(char *s) {
    for (; *s; s++)
        if ((unsigned char)*s < 0x20 || (unsigned char)*s == 0x7f) *s = '?';
}

int poise_error_set(poise_error *err, const char *fmt, ...) {
    if (!err) return -1;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->message, sizeof err->message, fmt, ap);
    va_end(ap);
    one_line(err->message);
    return -1;
}

int poise_error_prefix(poise_error *err, const char *fmt, ...) {
    if (!err) return -1;
    char prefix[POISE_ERROR_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(prefix, sizeof prefix, fmt, ap);
    va_end(ap);
    char old[POISE_ERROR_MAX];
    memcpy(old, err->message, sizeof old);
    /* Truncation is intended: messages are capped at POISE_ERROR_MAX. */
    size_t n = strlen(prefix);
    if (n > sizeof err->message - 3) n = sizeof err->message - 3;
    memcpy(err->message, prefix, n);
    memcpy(err->message + n, ": ", 2);
    size_t room = sizeof err->message - n - 3, m = strlen(old);
    if (m > room) m = room;
    memcpy(err->message + n + 2, old, m);
    err->message[n + 2 + m] = '\0';
    one_line(err->message);
    return -1;
}

void poise_error_clear(poise_error *err) {
    if (err) err->message[0] = '\0';
}
