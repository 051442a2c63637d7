/* Direction-set search along unit vectors with Brent line minimisation (paper
 * section 5.2; the method of Numerical Recipes ch. 10, written fresh with box
 * bounds and a zero-objective early exit). */
#include "poise/optimizer.h"

#include <math.h>
#include <string.h>

#define GOLD 1.618033988749895
#define CGOLD 0.3819660112501051 /* 2 - GOLD */
#define LINE_MAX_EVALS 60

void poise_optimizer_options_default(poise_optimizer_options *o) {
    o->zero_tol = 1e-9;
    o->rel_tol = 1e-4;
    o->abs_tol = 1e-9;
    o->line_tol = 1e-4;
    o->initial_step = 0.05;
    o->max_iterations = 50;
    o->max_evaluations = 5000;
}

typedef struct line {
    poise_objective_fn f;
    void *user;
    double *x;
    int axis;
    int evals;
    double zero_tol;
} line;

static double at(line *L, double t) {
    double keep = L->x[L->axis];
    L->x[L->axis] = t;
    double v = L->f(L->x, L->user);
    L->x[L->axis] = keep;
    L->evals++;
    return isfinite(v) ? v : NAN;
}

/* Brent's minimisation of g on [a, b] from the interior point x with g(x) = fx.
 * Returns the best point in *xmin and its value. */
static double brent(line *L, double a, double b, double x, double fx, double tol, double *xmin) {
    double w = x, v = x, fw = fx, fv = fx, d = 0, e = 0;
    for (int it = 0; it < LINE_MAX_EVALS && fx > L->zero_tol; it++) {
        double xm = 0.5 * (a + b);
        double tol1 = tol + 1e-12 * fabs(x), tol2 = 2 * tol1;
        if (fabs(x - xm) <= tol2 - 0.5 * (b - a)) break;
        int golden = 1;
        if (fabs(e) > tol1) { /* try a parabola through x, w, v */
            double r = (x - w) * (fx - fv), q = (x - v) * (fx - fw);
            double p = (x - v) * q - (x - w) * r;
            q = 2 * (q - r);
            if (q > 0) p = -p;
            q = fabs(q);
            double etemp = e;
            e = d;
            if (!(fabs(p) >= fabs(0.5 * q * etemp) || p <= q * (a - x) || p >= q * (b - x))) {
                d = p / q;
                double u = x + d;
                if (u - a < tol2 || b - u < tol2) d = xm - x >= 0 ? tol1 : -tol1;
                golden = 0;
            }
        }
        if (golden) {
            e = x >= xm ? a - x : b - x;
            d = CGOLD * e;
        }
        double u = fabs(d) >= tol1 ? x + d : x + (d >= 0 ? tol1 : -tol1);
        double fu = at(L, u);
        if (isnan(fu)) return NAN;
        if (fu <= fx) {
            if (u >= x)
                a = x;
            else
                b = x;
            v = w, fv = fw, w = x, fw = fx, x = u, fx = fu;
        } else {
            if (u < x)
                a = u;
            else
                b = u;
            if (fu <= fw || w == x) {
                v = w, fv = fw, w = u, fw = fu;
            } else if (fu <= fv || v == x || v == w) {
                v = u, fv = fu;
            }
        }
    }
    *xmin = x;
    return fx;
}

static double clampd(double v, double lo, double hi) {
    return v < lo ? lo : v > hi ? hi : v;
}

/* Brackets a minimum along the axis (golden expansion, clipped to the bounds),
 * then refines it with Brent. */
static double line_min(line *L, double fx, double lo, double hi, double step, double tol) {
    double x0 = L->x[L->axis];
    if (fx <= L->zero_tol || hi <= lo) return fx;
    if (!(step > 0)) step = 0.05;
    double h = step;
    /* First probe: the side with room; if uphill, the other side. */
    double b = clampd(x0 + h, lo, hi);
    if (b == x0) b = clampd(x0 - h, lo, hi), h = -h;
    double fb = at(L, b);
    if (isnan(fb)) return NAN;
    if (fb > fx) {
        double c = clampd(x0 - h, lo, hi);
        if (c == x0) { /* at a bound, uphill inward: bracket [x0, b] */
            double xm;
            double fm = brent(L, fmin(x0, b), fmax(x0, b), x0, fx, tol, &xm);
            if (isnan(fm)) return NAN;
            L->x[L->axis] = xm;
            return fm;
        }
        double fc = at(L, c);
        if (isnan(fc)) return NAN;
        if (fc >= fx) { /* x0 is bracketed by c and b */
            double xm;
            double fm = brent(L, fmin(c, b), fmax(c, b), x0, fx, tol, &xm);
            if (isnan(fm)) return NAN;
            L->x[L->axis] = xm;
            return fm;
        }
        b = c, fb = fc, h = -h; /* go downhill the other way */
    }
    /* Downhill from x0 through b: expand until the value rises or a bound stops us. */
    double a = x0, fa = fx;
    while (fb > L->zero_tol && L->evals < LINE_MAX_EVALS) {
        double c = clampd(b + GOLD * (b - a), lo, hi);
        if (c == b) { /* the minimum is at the bound (or beyond it) */
            L->x[L->axis] = b;
            return fb;
        }
        double fc = at(L, c);
        if (isnan(fc)) return NAN;
        if (fc >= fb) { /* bracket a < b < c (in either direction) */
            double xm;
            double fm = brent(L, fmin(a, c), fmax(a, c), b, fb, tol, &xm);
            if (isnan(fm)) return NAN;
            L->x[L->axis] = xm;
            return fm;
        }
        a = b, fa = fb, b = c, fb = fc;
    }
    (void)fa;
    L->x[L->axis] = b;
    return fb;
}

double poise_line_minimize(poise_objective_fn f, void *user, double *x, int axis, double fx,
                           double lo, double hi, double step, double tol, int *evals) {
    line L = {f, user, x, axis, 0, -INFINITY};
    double v = line_min(&L, fx, lo, hi, step, tol);
    if (evals) *evals += L.evals;
    return v;
}

int poise_optimize(poise_objective_fn f, void *user, int n, double *x, const double *lo,
                   const double *hi, const double *step, const int *fixed,
                   const poise_optimizer_options *opt, poise_optimizer_result *res,
                   poise_error *err) {
    poise_optimizer_options defaults;
    if (!opt) poise_optimizer_options_default(&defaults), opt = &defaults;
    poise_optimizer_result r = {NAN, 0, 0, POISE_OPT_ZERO};
    if (res) *res = r;
    if (n < 1 || n > POISE_OPT_MAX_DIM)
        return poise_error_set(err, "optimizer: dimension %d outside 1..%d", n, POISE_OPT_MAX_DIM);
    for (int i = 0; i < n; i++) {
        if (!isfinite(x[i]) || isnan(lo[i]) || isnan(hi[i]) || lo[i] > hi[i])
            return poise_error_set(err,
                                   "optimizer: coordinate %d: start %g or bounds [%g, %g] invalid",
                                   i, x[i], lo[i], hi[i]);
        x[i] = clampd(x[i], lo[i], hi[i]);
    }
    double fx = f(x, user);
    r.evaluations = 1;
    if (!isfinite(fx)) {
        if (res) *res = r;
        return poise_error_set(err, "optimizer: objective is not finite at the start point");
    }
    while (fx > opt->zero_tol) {
        if (r.iterations >= opt->max_iterations) {
            r.stop = POISE_OPT_MAX_ITER;
            break;
        }
        if (r.evaluations >= opt->max_evaluations) {
            r.stop = POISE_OPT_MAX_EVAL;
            break;
        }
        double f_start = fx;
        r.iterations++;
        for (int i = 0; i < n && fx > opt->zero_tol; i++) {
            if (fixed && fixed[i]) continue;
            line L = {f, user, x, i, 0, opt->zero_tol};
            double s = step && step[i] > 0 ? step[i] : opt->initial_step;
            double fn = line_min(&L, fx, lo[i], hi[i], s, opt->line_tol);
            r.evaluations += L.evals;
            if (isnan(fn)) {
                r.f = fx;
                if (res) *res = r;
                return poise_error_set(err,
                                       "optimizer: objective is not finite near coordinate %d "
                                       "= %g",
                                       i, x[i]);
            }
            fx = fn;
        }
        if (fx <= opt->zero_tol) break;
        if (f_start - fx < opt->rel_tol * fabs(fx) + opt->abs_tol) {
            r.stop = POISE_OPT_STALLED;
            break;
        }
    }
    r.f = fx;
    if (fx <= opt->zero_tol) r.stop = POISE_OPT_ZERO;
    if (res) *res = r;
    return 0;
}
