#include "poise/math.h"

/* Tait-Bryan decomposition of R = R_i(a) R_j(b) R_k(c) for any permutation
 * (i, j, k): with s = +1 for cyclic orders and -1 otherwise,
 *   b = asin(s R[i][k]) (computed with atan2), a = atan2(-s R[j][k], R[k][k]), c = atan2(-s
 * R[i][j], R[i][i]). */
void poise_quat_to_euler(poise_quat q, poise_euler_order order, double angles[3]) {
    int ax[3];
    poise_euler_axes(order, ax);
    const int i = ax[0], j = ax[1], k = ax[2];
    const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
    poise_mat3 R = poise_quat_to_mat3(poise_quat_normalize(q));
#define M(r, c) R.m[3 * (r) + (c)]
    double sb = s * M(i, k);
    if (sb > 1.0) sb = 1.0;
    if (sb < -1.0) sb = -1.0;
    /* atan2 keeps full precision near +-pi/2 where asin does not. */
    double cb = sqrt(M(i, i) * M(i, i) + M(i, j) * M(i, j));
    double b = atan2(s * M(i, k), cb), a, c;
    if (cb > 1e-12) {
        a = atan2(-s * M(j, k), M(k, k));
        c = atan2(-s * M(i, j), M(i, i));
    } else {
        /* Gimbal lock: only a +/- c is determined; put it all in a. */
        c = 0.0;
        a = atan2(s * M(k, j), M(j, j));
    }
#undef M
    angles[0] = a, angles[1] = b, angles[2] = c;
}

static double wrap_near(double a, double ref) {
    double d = a - ref;
    d -= 2.0 * POISE_PI * floor(d / (2.0 * POISE_PI) + 0.5);
    return ref + d;
}

void poise_quat_to_euler_near(poise_quat q, poise_euler_order order, const double near[3],
                              double angles[3]) {
    double p[3], alt[3];
    poise_quat_to_euler(q, order, p);
    alt[0] = p[0] + POISE_PI, alt[1] = POISE_PI - p[1], alt[2] = p[2] + POISE_PI;
    double e0 = 0, e1 = 0;
    for (int i = 0; i < 3; i++) {
        p[i] = wrap_near(p[i], near[i]);
        alt[i] = wrap_near(alt[i], near[i]);
        e0 += (p[i] - near[i]) * (p[i] - near[i]);
        e1 += (alt[i] - near[i]) * (alt[i] - near[i]);
    }
    const double *best = e1 < e0 ? alt : p;
    angles[0] = best[0], angles[1] = best[1], angles[2] = best[2];
}
