/* Penalty functions of the body shape solver (paper section 5.2, Figure 5).
 *
 * A penalty scores how far a parameter lies from a desired value. It is built of
 * four cubic Hermite segments, two on each side of the desired value:
 *
 *   basin: [d, d + w]      rises gently from 0 (slope 0) to `floor` at the basin
 *                           edge: any value inside the basin is nearly as good as d
 *   wall:  [d + w, d + w + 1/k]  rises from `floor` to 1 with end slope 2k
 *   beyond the wall the penalty continues linearly with slope 2k (C1 everywhere)
 *
 * and mirrored on the low side with that side's width and steepness. With no basin
 * (w = 0) a side is exactly the quadratic (k x)^2 out to x = 1/k, then linear: a
 * Huber-like penalty whose "steepness" k is 1 / (distance at which it reaches 1).
 * The function is smooth, has flat basins or steep sides as wanted, and is made
 * asymmetric by giving the two sides different widths or steepness, which favours
 * solutions on the gentler side (the paper's three desired features).
 *
 * Units are those of the parameter (radians for amplitudes, metres for reach
 * distances). All functions are pure. */
#ifndef POISE_PENALTY_H
#define POISE_PENALTY_H

#ifdef __cplusplus
extern "C" {
#endif

/* The shape of one penalty, as an animator sets it. */
typedef struct poise_penalty {
    double desired;   /* the set point d, parameter units */
    double width;     /* basin half-width w >= 0 (same on both sides before asymmetry) */
    double steepness; /* k > 0: the wall reaches penalty 1 at 1/k past the basin edge */
    /* Asymmetry in (-1, 1): the high side's steepness is k (1 + a) and the low
     * side's k (1 - a); a > 0 makes values above d costlier (favours the low side).
     * The basin widths are w (1 - a) above and w (1 + a) below, so the favoured
     * side also gets the wider basin. 0 is symmetric. */
    double asymmetry;
    /* Extra basin width added to one side only: low side then high side (>= 0).
     * Lets a penalty be one-sided: e.g. a reach distance with low_open = 1e9
     * costs nothing when the target is closer than desired. */
    double low_open, high_open;
} poise_penalty;

/* Penalty value at the edge of a wide basin (k w >= 1), as a fraction of the wall
 * height 1; narrower basins have the floor FLOOR (k w)^2. */
#define POISE_PENALTY_FLOOR 0.01

/* A symmetric penalty without basin: (k (x - d))^2 near d. */
poise_penalty poise_penalty_make(double desired, double width, double steepness, double asymmetry);

/* Checks the fields: finite, width >= 0, steepness > 0, |asymmetry| < 1, opens
 * >= 0 (1e300 allowed for "open"). Returns 0 if valid, else -1 and, if what is
 * non-NULL, sets *what to a static string naming the bad field. */
int poise_penalty_check(const poise_penalty *p, const char **what);

/* Penalty at x (>= 0, 0 at the desired value). */
double poise_penalty_eval(const poise_penalty *p, double x);

/* Penalty and its derivative at x. */
double poise_penalty_eval_d(const poise_penalty *p, double x, double *dfdx);

/* One cubic Hermite segment on [x0, x1] through (x0, p0) with slope m0 and
 * (x1, p1) with slope m1, evaluated at x (any x; extrapolates the cubic). */
double poise_hermite(double x0, double p0, double m0, double x1, double p1, double m1, double x);

#ifdef __cplusplus
}
#endif
#endif
