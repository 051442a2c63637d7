/* Direction-set search along unit vectors with Brent line minimisation (paper
 * section 5.2; the method of Numerical Recipes ch. 10, written fresh with box
 * bounds and a zero-objective early exit), optionally with Powell's direction
 * update. */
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
    o->pattern_move = 0;
    o->powell = 0;
}

/* A line through x0 along dir (a unit vector for the coordinate lines, the
 * iteration's net move for the pattern line); points are x0 + t dir. */
typedef struct line {
    poise_objective_fn f;
    void *user;
    int n;
    const double *x0, *dir;
    double *work;
    int evals;
    double zero_tol;
} line;

static double at(line *L, double t) {
    for (int i = 0; i < L->n; i++)
        L->work[i] = L->x0[i] + t * L->dir[i];
    double v = L->f(L->work, L->user);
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

/* Brackets a minimum along the line (golden expansion, clipped to [lo, hi] in
 * t, which contains 0), then refines it with Brent. fx = f at t = 0. Returns the
 * best value and its t in *tbest. */
static double line_min(line *L, double fx, double lo, double hi, double step, double tol,
                       double *tbest) {
    *tbest = 0;
    if (fx <= L->zero_tol || hi <= lo) return fx;
    if (!(step > 0)) step = 0.05;
    double h = step;
    /* First probe: the side with room; if uphill, the other side. */
    double b = clampd(h, lo, hi);
    if (b == 0) b = clampd(-h, lo, hi), h = -h;
    double fb = at(L, b);
    if (isnan(fb)) return NAN;
    if (fb > fx) {
        double c = clampd(-h, lo, hi);
        if (c == 0) { /* at a bound, uphill inward: bracket [0, b] */
            return brent(L, fmin(0, b), fmax(0, b), 0, fx, tol, tbest);
        }
        double fc = at(L, c);
        if (isnan(fc)) return NAN;
        if (fc >= fx) /* 0 is bracketed by c and b */
            return brent(L, fmin(c, b), fmax(c, b), 0, fx, tol, tbest);
        b = c, fb = fc, h = -h; /* go downhill the other way */
    }
    /* Downhill from 0 through b: expand until the value rises or a bound stops us. */
    double a = 0;
    while (fb > L->zero_tol && L->evals < LINE_MAX_EVALS) {
        double c = clampd(b + GOLD * (b - a), lo, hi);
        if (c == b) break; /* the minimum is at the bound (or beyond it) */
        double fc = at(L, c);
        if (isnan(fc)) return NAN;
        if (fc >= fb) /* bracket a < b < c (in either direction) */
            return brent(L, fmin(a, c), fmax(a, c), b, fb, tol, tbest);
        a = b, b = c, fb = fc;
    }
    *tbest = b;
    return fb;
}

/* One line search from x along dir within the box; moves x. */
static double search(poise_objective_fn f, void *user, int n, double *x, const double *dir,
                     const double *lo, const double *hi, double fx, double step, double tol,
                     double zero_tol, int *evals) {
    double x0[POISE_OPT_MAX_DIM], work[POISE_OPT_MAX_DIM];
    memcpy(x0, x, sizeof(double) * n);
    /* t range keeping x0 + t dir inside the box */
    double tlo = -INFINITY, thi = INFINITY;
    for (int i = 0; i < n; i++) {
        if (dir[i] > 0)
            tlo = fmax(tlo, (lo[i] - x0[i]) / dir[i]), thi = fmin(thi, (hi[i] - x0[i]) / dir[i]);
        else if (dir[i] < 0)
            tlo = fmax(tlo, (hi[i] - x0[i]) / dir[i]), thi = fmin(thi, (lo[i] - x0[i]) / dir[i]);
    }
    if (tlo > 0) tlo = 0;
    if (thi < 0) thi = 0;
    line L = {f, user, n, x0, dir, work, 0, zero_tol};
    double t;
    double v = line_min(&L, fx, tlo, thi, step, tol, &t);
    *evals += L.evals;
    if (isnan(v)) return NAN;
    for (int i = 0; i < n; i++)
        x[i] = clampd(x0[i] + t * dir[i], lo[i], hi[i]);
    return v;
}

double poise_line_minimize(poise_objective_fn f, void *user, int n, double *x, int axis, double fx,
                           double lo, double hi, double step, double tol, int *evals) {
    if (n < 1 || n > POISE_OPT_MAX_DIM || axis < 0 || axis >= n) return NAN;
    double dir[POISE_OPT_MAX_DIM] = {0}, blo[POISE_OPT_MAX_DIM], bhi[POISE_OPT_MAX_DIM];
    for (int i = 0; i < n; i++)
        blo[i] = x[i], bhi[i] = x[i];
    dir[axis] = 1.0, blo[axis] = lo, bhi[axis] = hi;
    int e = 0;
    double v = search(f, user, n, x, dir, blo, bhi, fx, step, tol, -INFINITY, &e);
    if (evals) *evals += e;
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
    /* The direction set: the unit vectors of the free coordinates; with the
     * Powell update, directions are replaced by net moves (kept unnormalised:
     * a step of t = 1 along one repeats that move). */
    double dirs[POISE_OPT_MAX_DIM][POISE_OPT_MAX_DIM];
    int unit[POISE_OPT_MAX_DIM]; /* coordinate of a unit direction, -1 once replaced */
    int m = 0;
    for (int i = 0; i < n; i++) {
        if (fixed && fixed[i]) continue;
        memset(dirs[m], 0, sizeof dirs[m]);
        dirs[m][i] = 1.0;
        unit[m++] = i;
    }
    while (fx > opt->zero_tol && m > 0) {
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
        double x_start[POISE_OPT_MAX_DIM];
        memcpy(x_start, x, sizeof(double) * n);
        int ibig = 0;
        double del = 0; /* largest decrease along one direction, and which */
        for (int k = 0; k < m && fx > opt->zero_tol; k++) {
            double s, tol;
            if (unit[k] >= 0) {
                int i = unit[k];
                s = step && step[i] > 0 ? step[i] : opt->initial_step;
                tol = opt->line_tol;
            } else {
                double len = 0;
                for (int i = 0; i < n; i++)
                    len += dirs[k][i] * dirs[k][i];
                s = 1.0, tol = opt->line_tol / sqrt(len);
            }
            double fn =
                search(f, user, n, x, dirs[k], lo, hi, fx, s, tol, opt->zero_tol, &r.evaluations);
            if (isnan(fn)) {
                r.f = fx;
                if (res) *res = r;
                if (unit[k] >= 0)
                    return poise_error_set(err,
                                           "optimizer: objective is not finite near coordinate "
                                           "%d = %g",
                                           unit[k], x[unit[k]]);
                return poise_error_set(err,
                                       "optimizer: objective is not finite along direction "
                                       "%d",
                                       k);
            }
            if (fx - fn > del) del = fx - fn, ibig = k;
            fx = fn;
        }
        double xit[POISE_OPT_MAX_DIM], len = 0;
        for (int i = 0; i < n; i++)
            xit[i] = x[i] - x_start[i], len += xit[i] * xit[i];
        int take_line = opt->pattern_move, replace = 0;
        if (opt->powell && fx > opt->zero_tol && len > 0) {
            /* Numerical Recipes' test: extrapolate the net move once more; replace
             * the direction of largest decrease by it only if the function is
             * still falling there and the decrease was not mostly along that one
             * direction (which keeps the set from collapsing onto a line). */
            double ptt[POISE_OPT_MAX_DIM];
            for (int i = 0; i < n; i++)
                ptt[i] = clampd(2 * x[i] - x_start[i], lo[i], hi[i]);
            double fptt = f(ptt, user);
            r.evaluations++;
            double fp = f_start;
            replace = isfinite(fptt) && fptt < fp &&
                      2 * (fp - 2 * fx + fptt) * (fp - fx - del) * (fp - fx - del) <
                          del * (fp - fptt) * (fp - fptt);
            take_line = take_line || replace;
        }
        if (take_line && fx > opt->zero_tol && len > 0) {
            /* A line along the iteration's net move (Powell's extrapolated
             * direction): cuts the zig-zag of coordinate steps in a valley across
             * the axes. t = 1 repeats the move. */
            double fn = search(f, user, n, x, xit, lo, hi, fx, 1.0, opt->line_tol / sqrt(len),
                               opt->zero_tol, &r.evaluations);
            if (isnan(fn)) {
                r.f = fx;
                if (res) *res = r;
                return poise_error_set(err,
                                       "optimizer: objective is not finite along the net move");
            }
            fx = fn;
            if (replace) {
                memcpy(dirs[ibig], dirs[m - 1], sizeof dirs[ibig]);
                unit[ibig] = unit[m - 1];
                memcpy(dirs[m - 1], xit, sizeof dirs[m - 1]);
                unit[m - 1] = -1;
            }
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
