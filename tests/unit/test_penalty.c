/* Penalties of four cubic Hermite segments: zero at the desired value, monotone
 * and C1 on each side, flat basins, steep walls, asymmetry, parameter checks. */
#include <math.h>

#include "check.h"
#include "poise/penalty.h"

/* Largest |f'(x) - central difference| over a sweep, and monotonicity. */
static void sweep(const poise_penalty *p, double lo, double hi, double *max_dev, int *monotone) {
    *max_dev = 0, *monotone = 1;
    double h = 1e-6, prev_hi = 0, prev_lo = 0;
    for (int i = 1; i <= 4000; i++) {
        double u = (hi - lo) * i / 4000.0;
        double xs[2] = {p->desired + u, p->desired - u};
        for (int s = 0; s < 2; s++) {
            double d, f = poise_penalty_eval_d(p, xs[s], &d);
            double fd =
                (poise_penalty_eval(p, xs[s] + h) - poise_penalty_eval(p, xs[s] - h)) / (2 * h);
            double dev = fabs(fd - d) / (1 + fabs(d));
            if (dev > *max_dev) *max_dev = dev;
            double *prev = s ? &prev_lo : &prev_hi;
            if (f < *prev - 1e-15) *monotone = 0;
            *prev = f;
        }
    }
}

int main(void) {
    /* No basin: (k u)^2 up to 1/k, then linear with slope 2k. */
    poise_penalty q = poise_penalty_make(0.2, 0.0, 4.0, 0.0);
    CHECK_NEAR(poise_penalty_eval(&q, 0.2), 0.0, 0, "zero at desired");
    CHECK_NEAR(poise_penalty_eval(&q, 0.3), (4 * 0.1) * (4 * 0.1), 1e-12,
               "quadratic inside the wall");
    CHECK_NEAR(poise_penalty_eval(&q, 0.2 - 0.25), 1.0, 1e-12, "reaches 1 at 1/k");
    CHECK_NEAR(poise_penalty_eval(&q, 0.2 + 0.25 + 0.5), 1.0 + 8.0 * 0.5, 1e-12, "linear beyond");

    /* Basin: nearly flat inside, wall outside; smooth everywhere. */
    poise_penalty b = poise_penalty_make(0.0, 0.3, 2.0, 0.0);
    double fin = poise_penalty_eval(&b, 0.15), edge = poise_penalty_eval(&b, 0.3);
    check_note("basin w=0.3 k=2: f(0.15)=%.5f f(0.3)=%.5f f(0.8)=%.5f", fin, edge,
               poise_penalty_eval(&b, 0.8));
    CHECK(fin <= 0.25 * POISE_PENALTY_FLOOR + 1e-12, "inside the basin f=%g", fin);
    CHECK_NEAR(edge, POISE_PENALTY_FLOOR * 0.36, 1e-12, "basin floor FLOOR (k w)^2 at its edge");
    CHECK_NEAR(poise_penalty_eval(&b, 0.8), 1.0, 1e-12, "wall reaches 1 at w + 1/k");
    double dev;
    int mono;
    sweep(&b, 0, 2.0, &dev, &mono);
    check_note("basin penalty: max |f' - finite difference| = %.2e", dev);
    CHECK(dev < 1e-5, "derivative matches (C1): %g", dev);
    CHECK(mono, "monotone away from the desired value");

    /* Narrow basins must stay monotone (the floor shrinks with (k w)^2). */
    poise_penalty n = poise_penalty_make(0.0, 1e-4, 50.0, 0.0);
    sweep(&n, 0, 0.2, &dev, &mono);
    CHECK(mono, "narrow basin monotone");
    /* The curvature jumps at the basin edge (C1, not C2): central differences
     * straddling it err by about h * jump / 2, so the tolerance is looser here. */
    CHECK(dev < 2e-3, "narrow basin C1: %g", dev);

    /* Asymmetry: a > 0 makes the high side costlier. */
    poise_penalty a = poise_penalty_make(1.0, 0.1, 3.0, 0.5);
    double hi = poise_penalty_eval(&a, 1.4), lo = poise_penalty_eval(&a, 0.6);
    check_note("asymmetry 0.5: f(d+0.4)=%.4f f(d-0.4)=%.4f", hi, lo);
    CHECK(hi > 2 * lo, "high side steeper: %g vs %g", hi, lo);
    sweep(&a, 0, 2.0, &dev, &mono);
    CHECK(mono && dev < 1e-5, "asymmetric penalty smooth and monotone (%g)", dev);

    /* One-sided (reach): open below, wall above. */
    poise_penalty r = poise_penalty_make(0.5, 0.0, 20.0, 0.0);
    r.low_open = 1e300;
    CHECK(poise_penalty_eval(&r, 0.1) < 1e-12, "open side costs nothing: %g",
          poise_penalty_eval(&r, 0.1));
    CHECK_NEAR(poise_penalty_eval(&r, 0.55), 1.0, 1e-12, "closed side");

    /* Checks. */
    const char *what = NULL;
    poise_penalty bad = poise_penalty_make(NAN, 0, 1, 0);
    CHECK(poise_penalty_check(&bad, &what) != 0 && what, "NaN desired rejected");
    bad = poise_penalty_make(0, -1, 1, 0);
    CHECK(poise_penalty_check(&bad, &what) != 0, "negative width rejected");
    bad = poise_penalty_make(0, 0, 0, 0);
    CHECK(poise_penalty_check(&bad, &what) != 0, "zero steepness rejected");
    bad = poise_penalty_make(0, 0, 1, 1.0);
    CHECK(poise_penalty_check(&bad, &what) != 0, "asymmetry 1 rejected");
    CHECK(poise_penalty_check(&r, &what) == 0, "open reach penalty valid");
    return check_done();
}
