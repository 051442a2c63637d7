// Helpers shared by the Ceres bridge translation units (fit/*_ceres.cc) only:
// never included from C. Root parametrisation, silencing, option translation,
// the shared corner cost and FK cache, the neck-twist rest prior.
#ifndef POISE_FIT_CERES_INTERNAL_HH
#define POISE_FIT_CERES_INTERNAL_HH

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <thread>

#include "poise/body.h"
#include "poise/camera.h"
#include "poise/fit_ceres.h"

namespace poise_ceres {

// Ceres logs through glog; before InitGoogleLogging glog writes WARNING and
// ERROR to stderr. We never initialise glog (the library must not own process
// state it does not need) and instead raise glog's minimum level once: only a
// FATAL (an abort anyway) could still print.
inline void quiet() {
    static std::once_flag once;
    std::call_once(once, [] {
        FLAGS_minloglevel = google::GLOG_FATAL;
        FLAGS_stderrthreshold = google::GLOG_FATAL;
        FLAGS_logtostderr = false;
    });
}

inline void base_options(const poise_ceres_options &o, ceres::Solver::Options *s) {
    s->logging_type = ceres::SILENT;
    s->minimizer_progress_to_stdout = false;
    s->minimizer_type = ceres::TRUST_REGION; // bounds need it
    s->trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    s->max_num_iterations = o.max_iterations;
    s->function_tolerance = o.function_tolerance;
    s->gradient_tolerance = o.gradient_tolerance;
    s->parameter_tolerance = o.parameter_tolerance;
    s->num_threads = 1;
    s->initial_trust_region_radius = o.cold_start ? 1e4 : 1e8;
}

// Threads for a multi-frame solve: opt.threads, 0 meaning every core.
inline int threads(const poise_ceres_options &o) {
    return o.threads > 0 ? o.threads
                         : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

inline poise_ceres_options options_or_default(const poise_ceres_options *o) {
    poise_ceres_options d;
    if (o) return *o;
    poise_ceres_options_default(&d);
    return d;
}

// exp(r) as a quaternion (rotation vector r, radians).
inline poise_quat rotvec_quat(const double *r) {
    double a = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    if (a < 1e-12) return poise_quat_normalize(poise_quat{1, 0.5 * r[0], 0.5 * r[1], 0.5 * r[2]});
    double s = std::sin(0.5 * a) / a;
    return poise_quat{std::cos(0.5 * a), r[0] * s, r[1] * s, r[2] * s};
}

// Left Jacobian of SO(3) at r (3x3 row-major): d exp(r)/dr expressed as a
// world-frame (left) angular increment, J = I + (1-cos a)/a^2 K + (a-sin a)/a^3 K^2.
inline void left_jacobian(const double *r, double J[9]) {
    double a2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2], a = std::sqrt(a2);
    double c1, c2;
    if (a < 1e-6) {
        c1 = 0.5 - a2 / 24.0, c2 = 1.0 / 6.0 - a2 / 120.0;
    } else {
        c1 = (1 - std::cos(a)) / a2, c2 = (a - std::sin(a)) / (a2 * a);
    }
    const double K[9] = {0, -r[2], r[1], r[2], 0, -r[0], -r[1], r[0], 0};
    double K2[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            K2[3 * i + j] = K[3 * i] * K[j] + K[3 * i + 1] * K[3 + j] + K[3 * i + 2] * K[6 + j];
    for (int i = 0; i < 9; i++)
        J[i] = (i % 4 == 0 ? 1.0 : 0.0) + c1 * K[i] + c2 * K2[i];
}

// 48 parameters (root t, root rotation-vector offset r, 42 angles) -> pose.
inline void params_to_pose(const double *x, poise_quat q0, poise_pose *pose) {
    pose->root_pos = poise_vec3{x[0], x[1], x[2]};
    pose->root_rot = poise_quat_normalize(poise_quat_mul(rotvec_quat(x + 3), q0));
    for (int i = 0; i < POISE_ANGLE_COUNT; i++)
        pose->angle[i] = x[6 + i];
}

// Pose -> parameters re-centred on its own orientation (r = 0), angles clamped
// into the limits (Ceres needs a feasible start).
inline void pose_to_params(const poise_pose &pose, double *x, poise_quat *q0) {
    x[0] = pose.root_pos.x, x[1] = pose.root_pos.y, x[2] = pose.root_pos.z;
    x[3] = x[4] = x[5] = 0;
    *q0 = poise_quat_normalize(pose.root_rot);
    for (int i = 0; i < POISE_ANGLE_COUNT; i++) {
        double lo, hi;
        poise_dof_limits(6 + i, &lo, &hi);
        x[6 + i] = std::min(hi, std::max(lo, pose.angle[i]));
    }
}

inline void set_angle_bounds(ceres::Problem *p, double *x) {
    for (int i = 0; i < POISE_ANGLE_COUNT; i++) {
        double lo, hi;
        poise_dof_limits(6 + i, &lo, &hi);
        p->SetParameterLowerBound(x, 6 + i, lo);
        p->SetParameterUpperBound(x, 6 + i, hi);
    }
}

// Converts the root-rotation columns of a 3 x 48 point Jacobian (left
// perturbation at zero) into derivatives with respect to r.
inline void root_columns_to_r(const double *Jl, double *J) {
    for (int row = 0; row < 3; row++) {
        double *c = J + row * POISE_DOF_COUNT + POISE_DOF_ROOT_RX;
        double w0 = c[0], w1 = c[1], w2 = c[2];
        for (int k = 0; k < 3; k++)
            c[k] = w0 * Jl[k] + w1 * Jl[3 + k] + w2 * Jl[6 + k];
    }
}

// The 2 x cols rows of d(pixel)/d(parameters): the projection's 2 x 3 Jacobian Jp
// times a 3 x cols Jacobian Jw of the world point (both row-major).
inline void chain_projection(const double Jp[6], const double *Jw, int cols, double *J) {
    for (int row = 0; row < 2; row++)
        for (int d = 0; d < cols; d++)
            J[row * cols + d] = Jp[3 * row] * Jw[d] + Jp[3 * row + 1] * Jw[cols + d] +
                                Jp[3 * row + 2] * Jw[2 * cols + d];
}

// FK of the last parameter vector seen, shared by the per-corner residual blocks
// of one pose block: FK runs once per evaluation, not per corner (in the clip
// smoother, whose corners each write their own chains' blocks, once per chain
// that changed: at most 7 times a frame). Keyed on the
// parameter values, so any evaluation order is right; not locked: the solver
// must run on one thread (num_threads = 1, which every solve here uses).
struct FkCache {
    const poise_body *body = nullptr;
    poise_quat q0;
    double x[POISE_DOF_COUNT];
    bool valid = false;
    poise_pose pose;
    poise_fk fk;
    double Jl[9];
    const poise_fk &get(const double *p) {
        if (!valid || std::memcmp(p, x, sizeof x)) {
            std::memcpy(x, p, sizeof x);
            params_to_pose(p, q0, &pose);
            poise_fk_compute(body, &pose, &fk);
            left_jacobian(p + 3, Jl);
            valid = true;
        }
        return fk;
    }
};

// One corner: 2 residuals, project(cam, X_joint local) - px; block: the pose.
class CornerCost : public ceres::SizedCostFunction<2, POISE_DOF_COUNT> {
  public:
    CornerCost(FkCache *cache, const poise_camera *cam, const poise_ceres_corner &c)
        : cache_(cache), cam_(cam), c_(c) {}
    bool Evaluate(double const *const *p, double *r, double **J) const override {
        const poise_fk &fk = cache_->get(p[0]);
        poise_vec3 w = poise_xform_apply(fk.joint[c_.joint], c_.local);
        double px[2], Jp[6];
        if (poise_camera_project(cam_, w, px, J ? Jp : nullptr)) return false;
        r[0] = px[0] - c_.px[0];
        r[1] = px[1] - c_.px[1];
        if (J && J[0]) {
            double Jw[3 * POISE_DOF_COUNT];
            poise_fk_jacobian(cache_->body, &cache_->pose, &fk, c_.joint, w, Jw);
            root_columns_to_r(cache_->Jl, Jw);
            chain_projection(Jp, Jw, POISE_DOF_COUNT, J[0]);
        }
        return true;
    }

  private:
    FkCache *cache_;
    const poise_camera *cam_;
    poise_ceres_corner c_;
};

inline void fill_summary(const ceres::Solver::Summary &s, double dt, poise_ceres_summary *out) {
    if (!out) return;
    out->iterations = static_cast<int>(s.iterations.size());
    out->initial_cost = s.initial_cost;
    out->final_cost = s.final_cost;
    out->time_s = dt;
    out->converged = s.termination_type == ceres::CONVERGENCE;
}

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The one split of a rotation no tag can see: twist of the neck against twist of
// the head (the head joint sits on the neck's twist axis), so when no tag of
// the layout rides on the neck segment (opt->hold_neck_twist) any share of the
// head's axial turn can sit in either. It is then held at rest and the head
// takes the turn, as the atlanto-axial joint (C1-C2)
// carries most of the head's axial rotation. 20 px per radian: 0.35 px for 1
// degree, nothing against any angle the corners do see; without it the share
// wandered to +-42 degrees on studio4 (and angle RMS with it).
constexpr int kRestDof = POISE_DOF_NECK_Y;
constexpr double kRestWeightPx = 20.0;
class RestPrior : public ceres::SizedCostFunction<1, POISE_DOF_COUNT> {
  public:
    bool Evaluate(double const *const *p, double *r, double **J) const override {
        r[0] = kRestWeightPx * p[0][kRestDof];
        if (J && J[0]) {
            std::memset(J[0], 0, sizeof(double) * POISE_DOF_COUNT);
            J[0][kRestDof] = kRestWeightPx;
        }
        return true;
    }
};

// The rotation vector of a unit quaternion (the shorter way round).
inline poise_vec3 quat_log(poise_quat q) {
    if (q.w < 0) q = poise_quat{-q.w, -q.x, -q.y, -q.z};
    double s = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
    if (s < 1e-12) return poise_vec3{2 * q.x, 2 * q.y, 2 * q.z};
    double a = 2 * std::atan2(s, q.w);
    return poise_vec3{q.x / s * a, q.y / s * a, q.z / s * a};
}

} // namespace poise_ceres

// The limits' active-set solve of one 48-DOF pose block (markers_ceres.cc).
void poise_ceres_solve_pose_with_limits(const ceres::Solver::Options &so, ceres::Problem *problem,
                                        double *x, signed char *held, ceres::Solver::Summary *s,
                                        int *iterations);

#endif
