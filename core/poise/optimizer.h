/* The shape solver's optimizer (paper section 5.2): a direction-set search along
 * the unit vectors of the parameter space, each line minimised by Brent's method
 * (inverse parabolic interpolation with golden-section safeguards, after
 * Numerical Recipes' mnbrak/brent, written fresh, with box bounds).
 *
 * The main loop minimises along each coordinate in turn; one pass over all the
 * coordinates is one iteration. It stops (the paper's rules) when the objective
 * is within `zero_tol` of zero, or when an iteration improves it by less than
 * `rel_tol * |f| + abs_tol` (no longer improving: a local minimum), or at
 * `max_iterations`. Derivative-free: the objective is only evaluated. */
#ifndef POISE_OPTIMIZER_H
#define POISE_OPTIMIZER_H

#include "poise/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define POISE_OPT_MAX_DIM 16

/* Objective: returns f(x) for x of the problem's dimension. It must be finite
 * wherever it is evaluated inside the bounds; a non-finite value stops the
 * search with an error. */
typedef double (*poise_objective_fn)(const double *x, void *user);

typedef struct poise_optimizer_options {
    /* Stop as soon as f <= zero_tol ("within tolerance of zero"). Default 1e-9.
     * Raise it to accept near-perfect poses sooner. */
    double zero_tol;
    /* Stop when one iteration lowers f by less than rel_tol * |f| + abs_tol.
     * Defaults 1e-4 and 1e-9. Lower them for more exact minima at more cost. */
    double rel_tol, abs_tol;
    /* Brent's stopping width on each line, parameter units (radians for
     * amplitudes). Default 1e-4 (0.006 deg). Each halving costs about one more
     * evaluation per line. */
    double line_tol;
    /* First bracketing step along each coordinate when no step is given per
     * coordinate. Default 0.05. */
    double initial_step;
    /* Iteration cap (passes over all coordinates). Default 50. */
    int max_iterations;
    /* Evaluation cap; the search stops with the best point so far. Default 5000. */
    int max_evaluations;
    /* 1: after each pass over the unit vectors, one more line minimisation along
     * the pass's net move (Powell's extrapolated direction; the direction set
     * stays the unit vectors). Cuts the zig-zag of coordinate steps along a
     * valley that crosses the axes (a reach constraint coupling every torso
     * amplitude). Default 0: the paper's plain unit-vector search. */
    int pattern_move;
    /* 1: Powell's direction-set update (Numerical Recipes `powell`): after each
     * pass the net move is extrapolated once (one evaluation); if f still falls
     * there and the pass's decrease was not mostly along one direction, a line
     * is minimised along the net move and that move replaces the direction of
     * largest decrease, so the set turns toward conjugate directions of a
     * coupled valley. Otherwise the set is kept and (when pattern_move is 1)
     * the net-move line is still taken. Default 0. */
    int powell;
} poise_optimizer_options;

/* Why the search stopped. */
typedef enum poise_opt_stop {
    POISE_OPT_ZERO = 0, /* objective within zero_tol of zero */
    POISE_OPT_STALLED,  /* no longer improving (local minimum) */
    POISE_OPT_MAX_ITER, /* max_iterations reached */
    POISE_OPT_MAX_EVAL  /* max_evaluations reached */
} poise_opt_stop;

typedef struct poise_optimizer_result {
    double f;        /* objective at the returned x */
    int iterations;  /* passes over the coordinates (0 if the start was within zero_tol) */
    int evaluations; /* objective evaluations, including the one at the start */
    poise_opt_stop stop;
} poise_optimizer_result;

void poise_optimizer_options_default(poise_optimizer_options *opt);

/* Minimises f over the box lo <= x <= hi (n <= POISE_OPT_MAX_DIM coordinates),
 * starting from x (clamped into the box), which receives the minimiser. step
 * (may be NULL) gives the first bracketing step per coordinate. fixed (may be
 * NULL) marks coordinates held constant (non-zero = fixed). Returns 0 on success,
 * -1 on bad arguments or a non-finite objective (x then holds the best point
 * found, res the state at that point). opt NULL means defaults. */
int poise_optimize(poise_objective_fn f, void *user, int n, double *x, const double *lo,
                   const double *hi, const double *step, const int *fixed,
                   const poise_optimizer_options *opt, poise_optimizer_result *res,
                   poise_error *err);

/* One bracketed Brent line minimisation of coordinate `axis` of the n-vector x
 * within [lo, hi], starting at the current x[axis] with known value fx (the
 * building block of poise_optimize; exposed for the tests). Returns the new f and
 * updates x[axis]; *evals is incremented by the evaluations used. A non-finite
 * objective returns NAN. */
double poise_line_minimize(poise_objective_fn f, void *user, int n, double *x, int axis, double fx,
                           double lo, double hi, double step, double tol, int *evals);

#ifdef __cplusplus
}
#endif
#endif
