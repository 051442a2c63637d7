// Marker fits on the canonical body (fit/poise/fit_ceres.h): per-frame pose
// solves and the joint subject calibration of poses and marker offsets. Analytic
// Jacobians from poise_fk_jacobian; see the header for the parametrisation.
#include <cstring>
#include <vector>

#include "ceres_internal.hh"

namespace {

using poise_ceres::left_jacobian;
using poise_ceres::params_to_pose;
using poise_ceres::root_columns_to_r;

// Residuals of one frame: 3 per active marker, sqrt(w) (X(pose)(local + off) -
// target). Parameter blocks: the 48-vector, then (optionally) one 3-vector offset
// per marker whose offset is free (offset_block[i] >= 1 gives its block index).
class FrameMarkerCost : public ceres::CostFunction {
  public:
    FrameMarkerCost(const poise_body *body, const poise_ceres_marker *m, int n,
                    const poise_vec3 *targets, const double *w, const poise_vec3 *fixed_offsets,
                    const std::vector<int> &offset_block, poise_quat q0)
        : body_(body), m_(m), targets_(targets), fixed_(fixed_offsets), q0_(q0),
          block_(offset_block) {
        for (int i = 0; i < n; i++) {
            double wi = w ? w[i] : 1.0;
            if (wi > 0) active_.push_back(i), sw_.push_back(std::sqrt(wi));
        }
        set_num_residuals(3 * static_cast<int>(active_.size()));
        mutable_parameter_block_sizes()->push_back(POISE_DOF_COUNT);
        int nblocks = 0;
        for (int b : block_)
            nblocks = std::max(nblocks, b);
        for (int b = 0; b < nblocks; b++)
            mutable_parameter_block_sizes()->push_back(3);
    }
    int active() const { return static_cast<int>(active_.size()); }

    bool Evaluate(double const *const *params, double *res, double **jac) const override {
        const double *x = params[0];
        poise_pose pose;
        params_to_pose(x, q0_, &pose);
        poise_fk fk;
        poise_fk_compute(body_, &pose, &fk);
        double Jl[9];
        if (jac && jac[0]) left_jacobian(x + 3, Jl);
        double J[3 * POISE_DOF_COUNT];
        const int nres = num_residuals();
        for (size_t a = 0; a < active_.size(); a++) {
            int i = active_[a];
            int b = block_.empty() ? 0 : block_[i];
            poise_vec3 off = b > 0 ? poise_vec3{params[b][0], params[b][1], params[b][2]}
                                   : (fixed_ ? fixed_[i] : poise_vec3{0, 0, 0});
            const poise_xform &X = fk.joint[m_[i].joint];
            poise_vec3 p = poise_xform_apply(X, poise_v3_add(m_[i].local, off));
            double s = sw_[a];
            res[3 * a + 0] = s * (p.x - targets_[i].x);
            res[3 * a + 1] = s * (p.y - targets_[i].y);
            res[3 * a + 2] = s * (p.z - targets_[i].z);
            if (!jac) continue;
            if (jac[0]) {
                poise_fk_jacobian(body_, &pose, &fk, m_[i].joint, p, J);
                root_columns_to_r(Jl, J);
                for (int r = 0; r < 3; r++) {
                    double *row = jac[0] + (3 * a + r) * POISE_DOF_COUNT;
                    const double *src = J + r * POISE_DOF_COUNT;
                    for (int d = 0; d < POISE_DOF_COUNT; d++)
                        row[d] = s * src[d];
                }
            }
            // Offset blocks: d p / d off = R_joint for this marker's own block, 0
            // for the others.
            const int nblocks = static_cast<int>(parameter_block_sizes().size()) - 1;
            poise_mat3 R = poise_quat_to_mat3(X.rot);
            for (int bb = 1; bb <= nblocks; bb++) {
                if (!jac[bb]) continue;
                for (int r = 0; r < 3; r++)
                    for (int c = 0; c < 3; c++)
                        jac[bb][(3 * a + r) * 3 + c] = bb == b ? s * R.m[3 * r + c] : 0.0;
            }
        }
        (void)nres;
        return true;
    }

  private:
    const poise_body *body_;
    const poise_ceres_marker *m_;
    const poise_vec3 *targets_;
    const poise_vec3 *fixed_;
    poise_quat q0_;
    std::vector<int> block_;
    std::vector<int> active_;
    std::vector<double> sw_;
};

// prior * offset (3 residuals, 1 block of 3).
class OffsetPrior : public ceres::SizedCostFunction<3, 3> {
  public:
    explicit OffsetPrior(double w) : w_(w) {}
    bool Evaluate(double const *const *p, double *r, double **J) const override {
        for (int k = 0; k < 3; k++)
            r[k] = w_ * p[0][k];
        if (J && J[0])
            for (int k = 0; k < 9; k++)
                J[0][k] = k % 4 == 0 ? w_ : 0.0;
        return true;
    }

  private:
    double w_;
};

// w_i * (angle_i - start_i) for the 42 joint angles of a 48-vector: one weight
// for all (w) or one per angle (per_angle, when not NULL).
class AngleDamping : public ceres::SizedCostFunction<POISE_ANGLE_COUNT, POISE_DOF_COUNT> {
  public:
    AngleDamping(const double *start, double w, const double *per_angle) {
        std::memcpy(start_, start + 6, sizeof start_);
        for (int i = 0; i < POISE_ANGLE_COUNT; i++)
            w_[i] = per_angle ? per_angle[i] : w;
    }
    bool Evaluate(double const *const *p, double *r, double **J) const override {
        for (int i = 0; i < POISE_ANGLE_COUNT; i++)
            r[i] = w_[i] * (p[0][6 + i] - start_[i]);
        if (J && J[0]) {
            std::memset(J[0], 0, sizeof(double) * POISE_ANGLE_COUNT * POISE_DOF_COUNT);
            for (int i = 0; i < POISE_ANGLE_COUNT; i++)
                J[0][i * POISE_DOF_COUNT + 6 + i] = w_[i];
        }
        return true;
    }

  private:
    double start_[POISE_ANGLE_COUNT];
    double w_[POISE_ANGLE_COUNT];
};

bool finite3(poise_vec3 v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

} // namespace

extern "C" void poise_ceres_options_default(poise_ceres_options *o) {
    o->max_iterations = 20;
    o->function_tolerance = 1e-8;
    o->gradient_tolerance = 1e-12;
    o->parameter_tolerance = 1e-8;
    o->damping = 1e-3;
    o->cold_start = 0;
    o->angle_damping = nullptr;
}

namespace {} // namespace

// Joint limits, enforced as an active set on top of Ceres rather than with
// Ceres' bounds: with any bound set, Ceres' trust-region minimizer runs a
// projected line search that costs an extra Jacobian per iteration, and it
// converged in ~48 iterations per frame where the unbounded solve takes ~6
// (measured on CMU 01_01, whose ankles sit at their limits). So:
// 1. angles held at a limit (held[d] = -1 lower, +1 upper; carried over from the
//    previous frame by the caller) are clamped and kept fixed (SubsetManifold);
// 2. solve; angles that left their range are clamped, held, and we solve again;
// 3. held angles whose cost gradient points back into the range are released
//    and we solve again.
// At the end every angle is within its limits and each held one has a gradient
// pushing outward: the first-order (KKT) conditions of the bounded problem.
// At most 6 solves; the caller's budget of iterations applies to each.
void poise_ceres_solve_pose_with_limits(const ceres::Solver::Options &so, ceres::Problem *problem,
                                        double *x, signed char *held, ceres::Solver::Summary *s,
                                        int *iterations) {
    *iterations = 0;
    for (int round = 0; round < 6; round++) {
        std::vector<int> fixed;
        for (int d = 6; d < POISE_DOF_COUNT; d++) {
            if (!held[d]) continue;
            double lo, hi;
            poise_dof_limits(d, &lo, &hi);
            x[d] = held[d] < 0 ? lo : hi;
            fixed.push_back(d);
        }
        if (fixed.empty())
            problem->SetManifold(x, nullptr);
        else
            problem->SetManifold(x, new ceres::SubsetManifold(POISE_DOF_COUNT, fixed));
        ceres::Solve(so, problem, s);
        *iterations += static_cast<int>(s->iterations.size());
        if (!s->IsSolutionUsable()) return;
        bool changed = false;
        for (int d = 6; d < POISE_DOF_COUNT; d++) {
            double lo, hi;
            poise_dof_limits(d, &lo, &hi);
            if (x[d] < lo) held[d] = -1, changed = true;
            if (x[d] > hi) held[d] = 1, changed = true;
        }
        if (changed || fixed.empty()) {
            if (changed) continue;
            return;
        }
        // Release held angles the data pull back inside.
        problem->SetManifold(x, nullptr);
        std::vector<double> g;
        double cost;
        ceres::Problem::EvaluateOptions eo;
        eo.parameter_blocks = {x};
        problem->Evaluate(eo, &cost, nullptr, &g, nullptr);
        for (int d : fixed)
            if ((held[d] > 0 && g[d] > 0) || (held[d] < 0 && g[d] < 0)) held[d] = 0, changed = true;
        if (!changed) return;
    }
    for (int d = 6; d < POISE_DOF_COUNT; d++) {
        double lo, hi;
        poise_dof_limits(d, &lo, &hi);
        x[d] = std::min(hi, std::max(lo, x[d]));
    }
}

extern "C" int poise_ceres_fit_markers(const poise_body *body, const poise_ceres_marker *markers,
                                       const poise_vec3 *offsets, int n, const poise_vec3 *targets,
                                       const double *w, const poise_ceres_options *opt,
                                       poise_pose *pose, signed char *held,
                                       poise_ceres_summary *summary, poise_error *err) {
    poise_ceres::quiet();
    auto t0 = std::chrono::steady_clock::now();
    poise_ceres_options o = poise_ceres::options_or_default(opt);
    for (int i = 0; i < n; i++)
        if ((!w || w[i] > 0) && !finite3(targets[i]))
            return poise_error_set(err, "marker fit: target %d is not finite", i);
    double x[POISE_DOF_COUNT];
    poise_quat q0;
    poise_ceres::pose_to_params(*pose, x, &q0);
    std::vector<int> no_blocks;
    auto *cost = new FrameMarkerCost(body, markers, n, targets, w, offsets, no_blocks, q0);
    if (cost->active() < 1) {
        delete cost;
        return poise_error_set(err, "marker fit: no marker with a positive weight");
    }
    ceres::Problem problem;
    problem.AddResidualBlock(cost, nullptr, x);
    if (o.damping > 0 || o.angle_damping)
        problem.AddResidualBlock(new AngleDamping(x, o.damping, o.angle_damping), nullptr, x);
    ceres::Solver::Options so;
    poise_ceres::base_options(o, &so);
    so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    ceres::Solver::Summary s;
    int iterations = 0;
    signed char held_local[POISE_DOF_COUNT] = {0};
    signed char *h = held ? held : held_local;
    poise_ceres_solve_pose_with_limits(so, &problem, x, h, &s, &iterations);
    if (!s.IsSolutionUsable())
        return poise_error_set(err, "marker fit: Ceres failed: %s", s.message.c_str());
    params_to_pose(x, q0, pose);
    poise_ceres::fill_summary(s, poise_ceres::seconds_since(t0), summary);
    if (summary) summary->iterations = iterations;
    return 0;
}
