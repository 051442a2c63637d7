/* The Ceres bridge: every Ceres problem poise solves, behind plain C. No Ceres or
 * Eigen type crosses this header, and Ceres/glog print nothing. */
#ifndef POISE_FIT_CERES_H
#define POISE_FIT_CERES_H

#include "poise/error.h"
#include "poise/math.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What a solve did. */
typedef struct poise_ceres_summary {
    int iterations;       /* minimizer iterations */
    double initial_cost;  /* 0.5 * sum of squared residuals, before */
    double final_cost;    /* after */
    double time_s;        /* wall time of the solve */
    int converged;        /* 1 if Ceres reported convergence */
} poise_ceres_summary;

/* Rigid alignment: the transform T minimising sum_i w_i |T(src_i) - dst_i|^2 (w
 * may be NULL for all ones), solved as a Ceres problem on a quaternion manifold,
 * started from *T (identity is fine for moderate rotations). n >= 3 points not all
 * collinear. 0 on success; summary may be NULL. */
int poise_ceres_rigid_align(const poise_vec3 *src, const poise_vec3 *dst, const double *w, int n,
                            poise_xform *T, poise_ceres_summary *summary, poise_error *err);

/* The Ceres version string, e.g. "2.1.0". */
const char *poise_ceres_version(void);

#ifdef __cplusplus
}
#endif
#endif
