/* A small deterministic random number generator for synthetic data (SplitMix64):
 * the same seed gives the same sequence on every platform, no global state.
 * Streams are derived from (seed, purpose) with poise_rng_derive so that adding a
 * consumer does not shift the numbers another one draws. */
#ifndef POISE_RNG_H
#define POISE_RNG_H

#include <math.h>
#include <stdint.h>

typedef struct poise_rng {
    uint64_t state;
} poise_rng;

static inline uint64_t poise_rng_next(poise_rng *r) {
    uint64_t z = (r->state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* A stream for (seed, purpose): purpose is any small constant naming the consumer. */
static inline poise_rng poise_rng_derive(uint64_t seed, uint64_t purpose) {
    poise_rng r = {seed ^ (purpose * 0xD1B54A32D192ED03ull)};
    poise_rng_next(&r);
    return r;
}

/* Uniform in [0, 1) with 53 random bits. */
static inline double poise_rng_uniform(poise_rng *r) {
    return (double)(poise_rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
}

/* Uniform in [lo, hi). */
static inline double poise_rng_range(poise_rng *r, double lo, double hi) {
    return lo + (hi - lo) * poise_rng_uniform(r);
}

/* Standard normal (Box-Muller; one value per call, deterministic). */
static inline double poise_rng_normal(poise_rng *r) {
    double u = poise_rng_uniform(r), v = poise_rng_uniform(r);
    if (u < 1e-300) u = 1e-300;
    return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}

#endif
