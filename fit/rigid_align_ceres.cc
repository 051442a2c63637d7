// The Ceres bridge (see fit/poise/fit_ceres.h). C++ appears here and nowhere
// else in fit/ (DESIGN.md).
#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <chrono>
#include <vector>

#include "poise/fit_ceres.h"

namespace {

struct PointResidual {
    PointResidual(const poise_vec3 &s, const poise_vec3 &d, double w)
        : s_(s), d_(d), w_(std::sqrt(w)) {}
    template <typename T> bool operator()(const T *q, const T *t, T *r) const {
        const T p[3] = {T(s_.x), T(s_.y), T(s_.z)};
        T out[3];
        ceres::UnitQuaternionRotatePoint(q, p, out); // q = (w, x, y, z)
        r[0] = T(w_) * (out[0] + t[0] - T(d_.x));
        r[1] = T(w_) * (out[1] + t[1] - T(d_.y));
        r[2] = T(w_) * (out[2] + t[2] - T(d_.z));
        return true;
    }
    poise_vec3 s_, d_;
    double w_;
};

} // namespace

extern "C" int poise_ceres_rigid_align(const poise_vec3 *src, const poise_vec3 *dst,
                                       const double *w, int n, poise_xform *T,
                                       poise_ceres_summary *summary, poise_error *err) {
    if (n < 3) return poise_error_set(err, "rigid alignment needs at least 3 points, got %d", n);
    double q[4] = {T->rot.w, T->rot.x, T->rot.y, T->rot.z};
    double t[3] = {T->pos.x, T->pos.y, T->pos.z};
    ceres::Problem problem;
    for (int i = 0; i < n; i++) {
        double wi = w ? w[i] : 1.0;
        if (!(wi >= 0) ||
            !std::isfinite(src[i].x + src[i].y + src[i].z + dst[i].x + dst[i].y + dst[i].z))
            return poise_error_set(err, "rigid alignment: point %d is not finite", i);
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PointResidual, 3, 4, 3>(
                                     new PointResidual(src[i], dst[i], wi)),
                                 nullptr, q, t);
    }
    problem.SetManifold(q, new ceres::QuaternionManifold());
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.logging_type = ceres::SILENT;
    options.minimizer_progress_to_stdout = false;
    options.max_num_iterations = 100;
    ceres::Solver::Summary s;
    auto t0 = std::chrono::steady_clock::now();
    ceres::Solve(options, &problem, &s);
    double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!s.IsSolutionUsable())
        return poise_error_set(err, "rigid alignment: Ceres failed: %s", s.message.c_str());
    T->rot = poise_quat_normalize(poise_quat{q[0], q[1], q[2], q[3]});
    T->pos = poise_vec3{t[0], t[1], t[2]};
    if (summary) {
        summary->iterations = static_cast<int>(s.iterations.size());
        summary->initial_cost = s.initial_cost;
        summary->final_cost = s.final_cost;
        summary->time_s = dt;
        summary->converged = s.termination_type == ceres::CONVERGENCE;
    }
    return 0;
}

extern "C" const char *poise_ceres_version(void) {
    return CERES_VERSION_STRING;
}
