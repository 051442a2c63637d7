/* Direction-set search with Brent line minimisation: exact minima, stopping
 * rules, bounds, fixed coordinates, errors. */
#include <math.h>

#include "check.h"
#include "poise/optimizer.h"

typedef struct {
    int calls;
    double c[4];
} prob;

static double separable(const double *x, void *u) { /* zero at c */
    prob *p = u;
    p->calls++;
    double s = 0;
    for (int i = 0; i < 4; i++)
        s += (i + 1) * (x[i] - p->c[i]) * (x[i] - p->c[i]);
    return s;
}

static double coupled(const double *x, void *u) { /* min 0.25 at (1, -0.5) */
    prob *p = u;
    p->calls++;
    double a = x[0] - 1, b = x[1] + 0.5;
    return a * a + b * b + 0.6 * a * b + 0.25;
}

/* A narrow valley across all four axes (the shape of a reach coupling every
 * torso amplitude): 100 (sum x - 2)^2 + sum (x_i - i / 4)^2, minimum at
 * x_i = i/4 + (2 - 1.5) 100 / 401. */
static double valley(const double *x, void *u) {
    prob *p = u;
    p->calls++;
    double s = 0, q = 0;
    for (int i = 0; i < 4; i++)
        s += x[i], q += (x[i] - 0.25 * i) * (x[i] - 0.25 * i);
    return 100 * (s - 2) * (s - 2) + q;
}

static double line1(const double *x, void *u) {
    prob *p = u;
    p->calls++;
    return cosh(x[0] - 0.3) + 0.1; /* min 1.1 at 0.3 */
}

static double blows_up(const double *x, void *u) {
    (void)u;
    return x[0] > 0.02 ? NAN : (x[0] - 1) * (x[0] - 1);
}

int main(void) {
    poise_optimizer_options o;
    poise_optimizer_options_default(&o);
    poise_optimizer_result r;
    poise_error err;
    double lo[4] = {-5, -5, -5, -5}, hi[4] = {5, 5, 5, 5};

    /* Separable with zero minimum: each line hits its minimum, objective reaches zero. */
    prob p = {0, {0.4, -0.7, 1.3, 0.05}};
    double x[4] = {0, 0, 0, 0};
    CHECK(poise_optimize(separable, &p, 4, x, lo, hi, NULL, NULL, &o, &r, &err) == 0, "%s",
          err.message);
    check_note("separable 4-D: f=%.3g iterations=%d evaluations=%d stop=%d", r.f, r.iterations,
               r.evaluations, (int)r.stop);
    for (int i = 0; i < 4; i++)
        CHECK_NEAR(x[i], p.c[i], 1e-3, "separable minimiser");
    CHECK(r.iterations <= 2, "separable converges in <= 2 iterations (%d)", r.iterations);
    CHECK(r.evaluations == p.calls, "evaluations counted (%d vs %d)", r.evaluations, p.calls);

    /* Start at the minimum: zero iterations, one evaluation. */
    p.calls = 0;
    for (int i = 0; i < 4; i++)
        x[i] = p.c[i];
    poise_optimize(separable, &p, 4, x, lo, hi, NULL, NULL, &o, &r, &err);
    CHECK(r.iterations == 0 && r.evaluations == 1 && r.stop == POISE_OPT_ZERO,
          "start at zero: %d iterations %d evals", r.iterations, r.evaluations);

    /* Coupled quadratic with a non-zero minimum: stops when no longer improving. */
    p.calls = 0;
    double y[2] = {3, 3};
    poise_optimize(coupled, &p, 2, y, lo, hi, NULL, NULL, &o, &r, &err);
    check_note("coupled 2-D: x=(%.5f, %.5f) f=%.7f iterations=%d evals=%d stop=%d", y[0], y[1], r.f,
               r.iterations, r.evaluations, (int)r.stop);
    CHECK(r.stop == POISE_OPT_STALLED, "stalled stop (%d)", (int)r.stop);
    CHECK_NEAR(r.f, 0.25, 1e-4, "coupled minimum value");
    CHECK_NEAR(y[0], 1.0, 2e-2, "coupled x");
    CHECK_NEAR(y[1], -0.5, 2e-2, "coupled y");

    /* Bounds: minimum outside the box ends on the bound. */
    double lo2[4] = {-5, -5, -5, -5}, hi2[4] = {0.2, 5, 5, 5};
    double z[4] = {0, 0, 0, 0};
    p.calls = 0;
    poise_optimize(separable, &p, 4, z, lo2, hi2, NULL, NULL, &o, &r, &err);
    CHECK(z[0] <= 0.2 && z[0] > 0.2 - 1e-3, "bounded coordinate on its bound: %g", z[0]);

    /* Fixed coordinates are not moved. */
    int fixed[4] = {0, 1, 0, 0};
    double w[4] = {0, 0, 0, 0};
    poise_optimize(separable, &p, 4, w, lo, hi, NULL, fixed, &o, &r, &err);
    CHECK(w[1] == 0.0, "fixed coordinate untouched");
    CHECK_NEAR(w[2], 1.3, 1e-3, "free coordinate still minimised");

    /* Brent alone: few evaluations for a smooth 1-D function. */
    prob q = {0, {0}};
    double t[1] = {-1.0};
    int evals = 0;
    double f = poise_line_minimize(line1, &q, 1, t, 0, line1(t, &q), -5, 5, 0.1, 1e-5, &evals);
    check_note("Brent on cosh: x=%.6f f=%.9f in %d evaluations", t[0], f, evals);
    CHECK_NEAR(t[0], 0.3, 1e-4, "Brent minimiser");
    CHECK(evals < 30, "Brent evaluations %d", evals);

    /* Powell's direction update on the valley: the plain unit vectors zig-zag
     * down it; the update turns the set along it. Same tolerances for both. */
    {
        double fmin_expected = 0, xs[4];
        for (int i = 0; i < 4; i++) {
            xs[i] = 0.25 * i + 0.5 * 100 / 401.0;
            fmin_expected += 0.5 * 100 / 401.0 * 0.5 * 100 / 401.0;
        }
        fmin_expected += 100 * (0.5 - 4 * 0.5 * 100 / 401.0) * (0.5 - 4 * 0.5 * 100 / 401.0);
        int iters[3], evals[3];
        double fbest[3], xerr[3];
        for (int mode = 0; mode < 3; mode++) { /* unit, unit + pattern, Powell */
            poise_optimizer_options vo;
            poise_optimizer_options_default(&vo);
            vo.zero_tol = -1, vo.rel_tol = 1e-10, vo.abs_tol = 1e-12, vo.max_iterations = 500;
            vo.pattern_move = mode == 1, vo.powell = mode == 2;
            double xv[4] = {1, -1, 1, -1};
            p.calls = 0;
            CHECK(poise_optimize(valley, &p, 4, xv, lo, hi, NULL, NULL, &vo, &r, &err) == 0, "%s",
                  err.message);
            iters[mode] = r.iterations, evals[mode] = r.evaluations, fbest[mode] = r.f;
            xerr[mode] = 0;
            for (int i = 0; i < 4; i++)
                xerr[mode] = fmax(xerr[mode], fabs(xv[i] - xs[i]));
            CHECK(evals[mode] == p.calls, "evaluations counted (%d vs %d)", evals[mode], p.calls);
        }
        check_note("4-D valley (minimum %.6f): unit vectors %d iterations / %d evals (f %.8f, x "
                   "off %.1e), + pattern move %d / %d (x off %.1e), Powell %d / %d (x off %.1e)",
                   fmin_expected, iters[0], evals[0], fbest[0], xerr[0], iters[1], evals[1],
                   xerr[1], iters[2], evals[2], xerr[2]);
        CHECK(xerr[2] < 1e-3 && fabs(fbest[2] - fmin_expected) < 1e-6, "Powell finds the minimum");
        CHECK(iters[2] * 3 < iters[0] && evals[2] * 2 < evals[0],
              "Powell: far fewer iterations than the unit vectors (%d vs %d)", iters[2], iters[0]);
    }

    /* Non-finite objective: error, best point kept. */
    double v[1] = {0};
    double lo1 = -5, hi1 = 5;
    CHECK(poise_optimize(blows_up, NULL, 1, v, &lo1, &hi1, NULL, NULL, &o, &r, &err) != 0,
          "NaN objective is an error");
    check_note("NaN objective: %s", err.message);
    CHECK(v[0] <= 0.02, "best finite point kept: %g", v[0]);
    double bad[1] = {NAN};
    CHECK(poise_optimize(line1, &q, 1, bad, &lo1, &hi1, NULL, NULL, &o, &r, &err) != 0,
          "NaN start rejected");
    return check_done();
}
