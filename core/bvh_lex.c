/* The BVH reader's cursor: tokens, lines and numbers (see bvh_lex.h). */
#include "bvh_lex.h"

#include <locale.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int is_blank(char c) {
    return c == ' ' || c == '\t' || c == '\v' || c == '\f';
}
static int is_break(char c) {
    return c == '\n' || c == '\r';
}
static char lower(char c) {
    return (c >= 'A' && c <= 'Z') ? (char)(c - 'A' + 'a') : c;
}
static int is_digit(char c) {
    return c >= '0' && c <= '9';
}

void bvh_lex_init(bvh_lex *lx, const char *text, size_t len, const char *name, poise_error *err) {
    lx->p = text;
    lx->end = text + len;
    lx->line = 1;
    lx->last_line = 1;
    lx->name = name ? name : "<memory>";
    lx->err = err;
    /* a UTF-8 byte order mark is not content */
    if (len >= 3 && memcmp(text, "\xEF\xBB\xBF", 3) == 0) lx->p += 3;
}

/* Steps over one line break at the cursor (CRLF counts once). */
static void take_break(bvh_lex *lx) {
    if (*lx->p == '\r' && lx->p + 1 < lx->end && lx->p[1] == '\n') lx->p++;
    lx->p++;
    lx->line++;
}

static void token_at_cursor(bvh_lex *lx, bvh_token *t) {
    t->s = lx->p;
    t->line = lx->last_line = lx->line;
    while (lx->p < lx->end && !is_blank(*lx->p) && !is_break(*lx->p))
        lx->p++;
    t->n = (size_t)(lx->p - t->s);
}

int bvh_skip_blank(bvh_lex *lx) {
    while (lx->p < lx->end) {
        if (is_blank(*lx->p))
            lx->p++;
        else if (is_break(*lx->p))
            take_break(lx);
        else
            return 1;
    }
    return 0;
}

int bvh_next(bvh_lex *lx, bvh_token *t) {
    if (!bvh_skip_blank(lx)) {
        t->s = NULL, t->n = 0, t->line = lx->last_line;
        return 0;
    }
    token_at_cursor(lx, t);
    return 1;
}

int bvh_next_on_line(bvh_lex *lx, bvh_token *t) {
    while (lx->p < lx->end && is_blank(*lx->p))
        lx->p++;
    if (lx->p >= lx->end || is_break(*lx->p)) {
        t->s = NULL, t->n = 0, t->line = lx->line;
        return 0;
    }
    token_at_cursor(lx, t);
    return 1;
}

size_t bvh_rest_of_line(bvh_lex *lx, const char **s) {
    while (lx->p < lx->end && is_blank(*lx->p))
        lx->p++;
    const char *start = lx->p;
    if (start < lx->end && !is_break(*start)) lx->last_line = lx->line;
    while (lx->p < lx->end && !is_break(*lx->p))
        lx->p++;
    const char *stop = lx->p;
    while (stop > start && is_blank(stop[-1]))
        stop--;
    *s = start;
    return (size_t)(stop - start);
}

int bvh_starts_with(const char *s, size_t n, const char *keyword) {
    size_t k = strlen(keyword);
    if (n < k) return 0;
    for (size_t i = 0; i < k; i++)
        if (lower(s[i]) != lower(keyword[i])) return 0;
    return 1;
}

int bvh_token_is(const bvh_token *t, const char *keyword) {
    return t->s && t->n == strlen(keyword) && bvh_starts_with(t->s, t->n, keyword);
}

static int is_nonfinite_spelling(const char *s, size_t n) {
    if (n > 0 && (*s == '+' || *s == '-')) s++, n--;
    static const char *const words[] = {"nan", "inf", "infinity"};
    for (size_t i = 0; i < sizeof words / sizeof words[0]; i++)
        if (n == strlen(words[i]) && bvh_starts_with(s, n, words[i])) return 1;
    /* also "nan(...)" and "1.#INF"/"1.#QNAN" as printed by old MSVC runtimes */
    if (n >= 4 && bvh_starts_with(s, n, "nan(")) return 1;
    for (size_t i = 0; i + 1 < n; i++)
        if (s[i] == '#') return 1;
    return 0;
}

int bvh_parse_number(const char *s, size_t n, double *out) {
    /* Check the grammar ourselves: strtod would also take hex, nan and inf. */
    size_t i = 0, digits = 0;
    if (i < n && (s[i] == '+' || s[i] == '-')) i++;
    while (i < n && is_digit(s[i]))
        i++, digits++;
    size_t dot = n;
    if (i < n && s[i] == '.') {
        dot = i++;
        while (i < n && is_digit(s[i]))
            i++, digits++;
    }
    if (digits == 0) return is_nonfinite_spelling(s, n) ? -2 : -1;
    if (i < n && (s[i] == 'e' || s[i] == 'E')) {
        i++;
        if (i < n && (s[i] == '+' || s[i] == '-')) i++;
        size_t exp_digits = 0;
        while (i < n && is_digit(s[i]))
            i++, exp_digits++;
        if (exp_digits == 0) return -1;
    }
    if (i != n) return is_nonfinite_spelling(s, n) ? -2 : -1;
    char buf[512];
    if (n >= sizeof buf) return -3;
    memcpy(buf, s, n);
    buf[n] = '\0';
    /* strtod follows the C locale's decimal point; a host program may have set
     * another one (LC_NUMERIC), so translate ours. */
    const char *point = localeconv()->decimal_point;
    if (dot < n && point && point[0] && point[0] != '.' && point[1] == '\0') buf[dot] = point[0];
    char *stop = NULL;
    double v = strtod(buf, &stop);
    if (stop != buf + n) return -1;
    if (!isfinite(v)) return -3;
    *out = v;
    return 0;
}

const char *bvh_quote(const char *s, size_t n, char buf[64]) {
    size_t k = 0;
    for (size_t i = 0; i < n && k < 40; i++) {
        unsigned char c = (unsigned char)s[i];
        buf[k++] = (c >= 0x20 && c != 0x7f) ? (char)c : '?';
    }
    if (n > 40) buf[k++] = '.', buf[k++] = '.', buf[k++] = '.';
    buf[k] = '\0';
    return buf;
}

int bvh_fail(bvh_lex *lx, int line, const char *fmt, ...) {
    char msg[POISE_ERROR_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return poise_error_set(lx->err, "%s:%d: %s", lx->name, line, msg);
}
