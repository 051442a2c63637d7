/* Private to the BVH reader: a cursor over BVH text that knows its line number.
 *
 * BVH is whitespace-separated tokens, but a few things are line-based: a joint
 * name is the rest of its line, OFFSET values and CHANNELS names sit on their
 * keyword's line, and each motion row is one line. So the cursor offers both
 * "next token anywhere" and "next token on this line". Line breaks are LF, CRLF
 * or a lone CR; the text need not be NUL-terminated. */
#ifndef POISE_BVH_LEX_H
#define POISE_BVH_LEX_H

#include <stddef.h>

#include "poise/error.h"

typedef struct bvh_lex {
    const char *p, *end; /* cursor and end of text */
    int line;            /* 1-based line of the cursor */
    int last_line;       /* line of the last token read (end of input reports it) */
    const char *name;    /* file name for messages */
    poise_error *err;
} bvh_lex;

typedef struct bvh_token {
    const char *s; /* not NUL-terminated; NULL at end of input / end of line */
    size_t n;
    int line;
} bvh_token;

void bvh_lex_init(bvh_lex *lx, const char *text, size_t len, const char *name, poise_error *err);

/* Next token, crossing line breaks. Returns 0 (and t->s == NULL) at end of input;
 * t->line is then the line of the last token, where the file visibly ends. */
int bvh_next(bvh_lex *lx, bvh_token *t);
/* Next token on the cursor's line. Returns 0 at the end of the line (the cursor
 * stays before the line break). */
int bvh_next_on_line(bvh_lex *lx, bvh_token *t);
/* The rest of the cursor's line with blanks trimmed at both ends; the cursor
 * moves to the line break. Returns its length (0 when nothing is left). */
size_t bvh_rest_of_line(bvh_lex *lx, const char **s);
/* Moves the cursor to the start of the next non-blank line; 0 at end of input. */
int bvh_skip_blank(bvh_lex *lx);

/* Case-insensitive comparison of a token with a keyword. */
int bvh_token_is(const bvh_token *t, const char *keyword);
/* Case-insensitive "s starts with keyword". */
int bvh_starts_with(const char *s, size_t n, const char *keyword);

/* Parses a decimal number ([+-] digits [. digits] [e [+-] digits]) into a finite
 * double. Returns 0 on success; -1 when it is not a number, -2 for nan/inf
 * spellings, -3 when it is out of range (overflows to infinity). Independent of
 * the C locale's decimal point. */
int bvh_parse_number(const char *s, size_t n, double *out);

/* Quotes a token for an error message: printable, at most 40 characters. */
const char *bvh_quote(const char *s, size_t n, char buf[64]);

/* Sets err to "<name>:<line>: <message>" and returns -1. */
int bvh_fail(bvh_lex *lx, int line, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

#endif
