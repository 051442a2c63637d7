/* Penalties of four cubic Hermite segments (paper section 5.2, Figure 5). */
#include "poise/penalty.h"

#include <math.h>
#include <stddef.h>

double poise_hermite(double x0, double p0, double m0, double x1, double p1, double m1, double x) {
    double h = x1 - x0;
    double t = (x - x0) / h, t2 = t * t, t3 = t2 * t;
    return (2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + t) * h * m0 + (-2 * t3 + 3 * t2) * p1 +
           (t3 - t2) * h * m1;
}

static double hermite_d(double x0, double p0, double m0, double x1, double p1, double m1,
                        double x) {
    double h = x1 - x0;
    double t = (x - x0) / h, t2 = t * t;
    return ((6 * t2 - 6 * t) * p0 + (3 * t2 - 4 * t + 1) * h * m0 + (-6 * t2 + 6 * t) * p1 +
            (3 * t2 - 2 * t) * h * m1) /
           h;
}

poise_penalty poise_penalty_make(double desired, double width, double steepness, double asymmetry) {
    poise_penalty p = {desired, width, steepness, asymmetry, 0.0, 0.0};
    return p;
}

int poise_penalty_check(const poise_penalty *p, const char **what) {
    const char *bad = NULL;
    if (!isfinite(p->desired))
        bad = "desired value is not finite";
    else if (!(p->width >= 0) || !isfinite(p->width))
        bad = "basin width must be >= 0";
    else if (!(p->steepness > 0) || !isfinite(p->steepness))
        bad = "steepness must be > 0";
    else if (!(fabs(p->asymmetry) < 1))
        bad = "asymmetry must lie in (-1, 1)";
    else if (!(p->low_open >= 0) || !(p->high_open >= 0))
        bad = "open widths must be >= 0";
    if (what) *what = bad;
    return bad ? -1 : 0;
}

/* One side: distance u >= 0 past the desired value, basin width w, steepness k.
 * The basin is the quadratic h (u / w)^2 (a Hermite segment with those end
 * points); the wall meets penalty 1 with slope 2k; a w = 0 side is (k u)^2. The
 * basin floor h shrinks with (k w)^2 for narrow basins so that the slope handed
 * to the wall (2h / w <= 2 FLOOR k) stays below the wall's secant slope: every
 * segment is monotone and the whole curve is C1. */
static double side(double u, double w, double k, double *d) {
    double kw = k * w;
    double floor = POISE_PENALTY_FLOOR * (kw < 1 ? kw * kw : 1.0);
    if (w > 0 && u <= w) { /* basin: segment 1 */
        double m1 = 2 * floor / w;
        *d = hermite_d(0, 0, 0, w, floor, m1, u);
        return poise_hermite(0, 0, 0, w, floor, m1, u);
    }
    double p0 = w > 0 ? floor : 0, m0 = w > 0 ? 2 * floor / w : 0;
    double end = w + 1.0 / k;
    if (u <= end) { /* wall: segment 2 */
        *d = hermite_d(w, p0, m0, end, 1.0, 2 * k, u);
        return poise_hermite(w, p0, m0, end, 1.0, 2 * k, u);
    }
    *d = 2 * k;
    return 1.0 + 2 * k * (u - end);
}

double poise_penalty_eval_d(const poise_penalty *p, double x, double *dfdx) {
    double a = p->asymmetry, u = x - p->desired, d = 0, f;
    if (u >= 0) {
        f = side(u, p->width * (1 - a) + p->high_open, p->steepness * (1 + a), &d);
    } else {
        f = side(-u, p->width * (1 + a) + p->low_open, p->steepness * (1 - a), &d);
        d = -d;
    }
    if (dfdx) *dfdx = d;
    return f;
}

double poise_penalty_eval(const poise_penalty *p, double x) {
    return poise_penalty_eval_d(p, x, NULL);
}
