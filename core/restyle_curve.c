/* Curves over time and blend windows for the restyle (poise/restyle.h). */
#include <math.h>
#include <string.h>

#include "poise/restyle.h"

static const char *const ease_names[] = {"ease-in-out", "linear", "ease-in", "ease-out", "hold"};

const char *poise_ease_name(poise_ease e) {
    return (int)e >= 0 && e <= POISE_EASE_HOLD ? ease_names[e] : "?";
}

int poise_ease_from_name(const char *name) {
    for (int i = 0; i <= POISE_EASE_HOLD; i++)
        if (!strcmp(name, ease_names[i])) return i;
    return -1;
}

static double ease(poise_ease e, double u) {
    u = u < 0 ? 0 : u > 1 ? 1 : u;
    switch (e) {
    case POISE_EASE_LINEAR:
        return u;
    case POISE_EASE_IN:
        return u * u;
    case POISE_EASE_OUT:
        return 1 - (1 - u) * (1 - u);
    case POISE_EASE_HOLD:
        return u >= 1 ? 1 : 0;
    case POISE_EASE_IN_OUT:
    default:
        return u * u * (3 - 2 * u);
    }
}

void poise_curve_constant(poise_curve *c, double value) {
    memset(c, 0, sizeof *c);
    c->nkeys = 1;
    c->key[0].value = value;
    c->key[0].ease = POISE_EASE_HOLD;
}

double poise_curve_eval(const poise_curve *c, double f) {
    if (c->nkeys == 0) return 0;
    if (f <= c->key[0].at) return c->key[0].value;
    for (int k = 0; k + 1 < c->nkeys; k++) {
        const poise_curve_key *a = &c->key[k], *b = &c->key[k + 1];
        if (f < b->at) {
            double u = (f - a->at) / (b->at - a->at);
            return a->value + (b->value - a->value) * ease(a->ease, u);
        }
    }
    return c->key[c->nkeys - 1].value;
}

int poise_curve_check(const poise_curve *c, poise_error *err) {
    if (c->nkeys < 0 || c->nkeys > POISE_CURVE_MAX_KEYS)
        return poise_error_set(err, "curve: %d keys (at most %d)", c->nkeys, POISE_CURVE_MAX_KEYS);
    for (int k = 0; k < c->nkeys; k++) {
        if (!isfinite(c->key[k].at) || !isfinite(c->key[k].value))
            return poise_error_set(err, "key %d: not a finite number", k + 1);
        if ((int)c->key[k].ease < 0 || c->key[k].ease > POISE_EASE_HOLD)
            return poise_error_set(err, "key %d: unknown ease", k + 1);
        if (k > 0 && !(c->key[k].at > c->key[k - 1].at))
            return poise_error_set(err,
                                   "keys out of order: key %d at frame %g is not after key %d "
                                   "at frame %g",
                                   k + 1, c->key[k].at, k, c->key[k - 1].at);
    }
    return 0;
}

int poise_curve_moving(const poise_curve *c, double f) {
    for (int k = 0; k + 1 < c->nkeys; k++) {
        const poise_curve_key *a = &c->key[k], *b = &c->key[k + 1];
        if (a->value == b->value) continue;
        /* A hold jumps at b->at; a blend moves over (a->at, b->at). */
        double lo = a->ease == POISE_EASE_HOLD ? b->at : a->at, hi = b->at;
        if (f > lo - 1 - 1e-9 && f < hi + 1 + 1e-9) return 1;
    }
    return 0;
}

double poise_window_weight(const poise_window *w, double f) {
    if (f >= w->first && f <= w->last) return 1;
    if (f < w->first) {
        if (!(w->blend_in > 0)) return 0;
        return ease(w->ease, 1 - (w->first - f) / w->blend_in);
    }
    if (!(w->blend_out > 0)) return 0;
    return ease(w->ease, 1 - (f - w->last) / w->blend_out);
}
