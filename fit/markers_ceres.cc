// Marker fits on the canonical body (fit/poise/fit_ceres.h): per-frame pose
// solves, one reusable Ceres problem per solver. Analytic Jacobians (the
// columns of poise_fk_jacobian, each angle's axis computed once per
// evaluation); see the header for the parametrisation.
#include <cstdint>
#include <cstring>
#include <new>
#include <vector>

#include <Eigen/Dense>

#include "ceres_internal.hh"

namespace {

using poise_ceres::left_jacobian;
using poise_ceres::params_to_pose;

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
    o->hold_neck_twist = 0;
    o->second_start = 1;
    o->threads = 0;
}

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

// ---- the reusable marker solver ----
//
// One parameter block of 48 (root tx, ty, tz, rx, ry, rz with r a rotation
// vector on the left of q0, then the 42 angles) and one residual block: 3 rows
// per marker, then the 42 rows of the angle damping prior. The limits' active
// set holds an angle by zeroing its Jacobian column (its damping row included):
// with a zero column and zero gradient the Levenberg-Marquardt step leaves it
// exactly where it was clamped. (A SubsetManifold on the block cost a dense
// 48 x 48 plus-Jacobian product per evaluation, ~40% of the tracking time on
// CMU 131_01, whose ankles sit at their limits; one block per angle with
// SetParameterBlockConstant cost ~15% in Ceres' per-block Jacobian writes.)

namespace {

constexpr int kAngles = POISE_ANGLE_COUNT;

// State the cost function reads, owned by the solver and updated between
// solves (Ceres holds only the cost function, which points here).
struct MarkerFrame {
    const poise_body *body = nullptr;
    std::vector<poise_ceres_marker> m;
    std::vector<poise_vec3> off;                 // per marker, in the carrying joint's frame
    std::vector<poise_vec3> target;              // per marker, world
    std::vector<double> sw;                      // sqrt(weight) per marker; 0 leaves it out
    std::vector<uint64_t> ancestors;             // per marker: bit i = angle i moves it
    std::vector<poise_vec3> p;                   // scratch of MarkerCost: marker world positions
    double w[kAngles] = {}, start[kAngles] = {}; // damping prior w (angle - start)
    bool held[kAngles] = {};                     // held at a limit: column zeroed
    bool all_columns = false;                    // held columns too (gradient test)
    poise_quat q0{1, 0, 0, 0};
};

// Residuals sqrt(w) (X(pose)(local + off) - target) per marker, then
// w_i (angle_i - start_i). One forward kinematics per evaluation; each angle's
// world axis and origin computed once and shared by every marker it moves.
class MarkerCost : public ceres::CostFunction {
  public:
    explicit MarkerCost(MarkerFrame *F) : F_(F) {
        set_num_residuals(3 * static_cast<int>(F->m.size()) + kAngles);
        mutable_parameter_block_sizes()->push_back(POISE_DOF_COUNT);
    }

    bool Evaluate(double const *const *params, double *res, double **jac) const override {
        MarkerFrame &F = *F_;
        const double *x = params[0];
        poise_pose pose;
        params_to_pose(x, F.q0, &pose);
        poise_fk fk;
        poise_fk_compute(F.body, &pose, &fk);
        const int n = static_cast<int>(F.m.size());
        std::vector<poise_vec3> &p = F.p; // scratch: one solver is used by one thread
        for (int a = 0; a < n; a++) {
            const poise_xform &X = fk.joint[F.m[a].joint];
            p[a] = poise_xform_apply(X, poise_v3_add(F.m[a].local, F.off[a]));
            double s = F.sw[a];
            res[3 * a + 0] = s * (p[a].x - F.target[a].x);
            res[3 * a + 1] = s * (p[a].y - F.target[a].y);
            res[3 * a + 2] = s * (p[a].z - F.target[a].z);
        }
        for (int i = 0; i < kAngles; i++)
            res[3 * n + i] = F.w[i] * (x[6 + i] - F.start[i]);
        if (!jac || !jac[0]) return true;
        constexpr int C = POISE_DOF_COUNT;
        double *J = jac[0];
        std::memset(J, 0, sizeof(double) * static_cast<size_t>(num_residuals()) * C);
        double Jl[9];
        left_jacobian(x + 3, Jl);
        for (int a = 0; a < n; a++) {
            double s = F.sw[a];
            // d p / d (world rotation w) = -[p - root]x; times Jl for r.
            poise_vec3 d = poise_v3_sub(p[a], pose.root_pos);
            const double K[9] = {0, d.z, -d.y, -d.z, 0, d.x, d.y, -d.x, 0};
            for (int r = 0; r < 3; r++) {
                double *row = J + (3 * a + r) * C;
                row[r] = s;
                for (int c = 0; c < 3; c++)
                    row[3 + c] = s * (K[3 * r] * Jl[c] + K[3 * r + 1] * Jl[3 + c] +
                                      K[3 * r + 2] * Jl[6 + c]);
            }
        }
        // World axis and origin of each angle: R = Rz Rx Ry, so Z is the parent's
        // axis, X is turned by Rz, Y by Rz Rx (as poise_fk_jacobian).
        for (int j = 1; j < POISE_JOINT_COUNT; j++) {
            poise_quat acc = fk.joint[poise_joint_parent(j)].rot;
            const poise_vec3 origin = fk.joint[j].pos;
            static const int order[3] = {2, 0, 1};
            for (int k = 0; k < 3; k++) {
                int axis = order[k], d = poise_joint_dof(j, axis);
                if (d < 0) continue;
                const int i = d - 6;
                if (F.all_columns || !F.held[i]) {
                    poise_vec3 e = {axis == 0 ? 1.0 : 0.0, axis == 1 ? 1.0 : 0.0,
                                    axis == 2 ? 1.0 : 0.0};
                    poise_vec3 w = poise_quat_rotate(acc, e);
                    const uint64_t bit = uint64_t{1} << i;
                    for (int a = 0; a < n; a++) {
                        if (!(F.ancestors[a] & bit)) continue;
                        poise_vec3 c = poise_v3_cross(w, poise_v3_sub(p[a], origin));
                        double s = F.sw[a];
                        J[(3 * a) * C + d] = s * c.x;
                        J[(3 * a + 1) * C + d] = s * c.y;
                        J[(3 * a + 2) * C + d] = s * c.z;
                    }
                    J[(3 * n + i) * C + d] = F.w[i];
                }
                acc = poise_quat_mul(acc, poise_quat_about(axis, pose.angle[i]));
            }
        }
        return true;
    }

  private:
    MarkerFrame *F_;
};

} // namespace

struct poise_ceres_marker_solver {
    MarkerFrame F;
    double x[POISE_DOF_COUNT] = {};
    double radius = 0;
    MarkerCost *cost = nullptr; // owned by problem
    ceres::Problem problem;

    static ceres::Problem::Options problem_options() {
        ceres::Problem::Options o;
        o.enable_fast_removal = false; // nothing is ever removed
        return o;
    }
    poise_ceres_marker_solver() : problem(problem_options()) {}

    // Gradient of the cost (0.5 |r|^2) with respect to the angles in `which`.
    void angle_gradient(const std::vector<int> &which, double *g) {
        const size_t nr = static_cast<size_t>(cost->num_residuals());
        std::vector<double> r(nr), J(nr * POISE_DOF_COUNT);
        double *jac[1] = {J.data()};
        const double *params[1] = {x};
        F.all_columns = true;
        cost->Evaluate(params, r.data(), jac);
        F.all_columns = false;
        for (int i : which) {
            double acc = 0;
            for (size_t row = 0; row < nr; row++)
                acc += r[row] * J[row * POISE_DOF_COUNT + 6 + i];
            g[i] = acc;
        }
    }

    // The active-set loop of poise_ceres_solve_pose_with_limits on this
    // problem, holding angles by zeroing their columns.
    void solve_with_limits(const ceres::Solver::Options &so, signed char *held,
                           ceres::Solver::Summary *s, int *iterations) {
        *iterations = 0;
        bool released[kAngles] = {};
        for (int round = 0; round < 6; round++) {
            std::vector<int> fixed;
            for (int i = 0; i < kAngles; i++) {
                const int d = 6 + i;
                if (held[d]) {
                    double lo, hi;
                    poise_dof_limits(d, &lo, &hi);
                    x[d] = held[d] < 0 ? lo : hi;
                    fixed.push_back(i);
                }
                F.held[i] = held[d] != 0;
            }
            ceres::Solve(so, &problem, s);
            for (const auto &it : s->iterations)
                if (it.iteration > 0 && it.step_is_successful) radius = it.trust_region_radius;
            *iterations += static_cast<int>(s->iterations.size());
            if (!s->IsSolutionUsable()) return;
            bool changed = false;
            for (int i = 0; i < kAngles; i++) {
                double lo, hi;
                poise_dof_limits(6 + i, &lo, &hi);
                if (x[6 + i] < lo) held[6 + i] = -1, changed = true;
                if (x[6 + i] > hi) held[6 + i] = 1, changed = true;
            }
            if (changed) continue;
            if (fixed.empty()) return;
            // Release held angles the data pull back inside, each at most once
            // per call: an angle the data barely see (a twist) can otherwise
            // cycle held -> released -> out of range -> held (measured: up to 6
            // solves of 20 iterations on CMU 131_01).
            double g[kAngles];
            angle_gradient(fixed, g);
            for (int i : fixed) {
                signed char &h = held[6 + i];
                if (released[i]) continue;
                if ((h > 0 && g[i] > 0) || (h < 0 && g[i] < 0))
                    h = 0, released[i] = true, changed = true;
            }
            if (!changed) return;
        }
        for (int i = 0; i < kAngles; i++) {
            double lo, hi;
            poise_dof_limits(6 + i, &lo, &hi);
            x[6 + i] = std::min(hi, std::max(lo, x[6 + i]));
        }
    }
};

extern "C" int poise_ceres_marker_solver_new(const poise_body *body,
                                             const poise_ceres_marker *markers, int n,
                                             poise_ceres_marker_solver **out, poise_error *err) {
    *out = nullptr;
    if (n < 1) return poise_error_set(err, "marker fit: no marker with a positive weight");
    for (int a = 0; a < n; a++)
        if (markers[a].joint < 0 || markers[a].joint >= POISE_JOINT_COUNT)
            return poise_error_set(err, "marker fit: marker %d on joint %d", a, markers[a].joint);
    poise_ceres::quiet();
    auto *S = new (std::nothrow) poise_ceres_marker_solver;
    if (!S) return poise_error_set(err, "marker fit: out of memory");
    MarkerFrame &F = S->F;
    F.body = body;
    F.m.assign(markers, markers + n);
    F.off.assign(static_cast<size_t>(n), poise_vec3{0, 0, 0});
    F.target.assign(static_cast<size_t>(n), poise_vec3{0, 0, 0});
    F.sw.assign(static_cast<size_t>(n), 1.0);
    F.ancestors.assign(static_cast<size_t>(n), 0);
    F.p.assign(static_cast<size_t>(n), poise_vec3{0, 0, 0});
    for (int a = 0; a < n; a++)
        for (int j = markers[a].joint; j > 0; j = poise_joint_parent(j))
            for (int d = poise_joint_first_dof(j);
                 d < poise_joint_first_dof(j) + poise_joint_dof_count(j); d++)
                F.ancestors[a] |= uint64_t{1} << (d - 6);
    S->problem.AddParameterBlock(S->x, POISE_DOF_COUNT);
    S->cost = new MarkerCost(&F);
    S->problem.AddResidualBlock(S->cost, nullptr, S->x);
    *out = S;
    return 0;
}

extern "C" void poise_ceres_marker_solver_free(poise_ceres_marker_solver *S) {
    delete S;
}

extern "C" int poise_ceres_marker_solver_solve(poise_ceres_marker_solver *S,
                                               const poise_vec3 *offsets, const poise_vec3 *targets,
                                               const double *w, const poise_ceres_options *opt,
                                               poise_pose *pose, signed char *held,
                                               poise_ceres_summary *summary, poise_error *err) {
    auto t0 = std::chrono::steady_clock::now();
    poise_ceres_options o = poise_ceres::options_or_default(opt);
    MarkerFrame &F = S->F;
    const int n = static_cast<int>(F.m.size());
    int active = 0;
    for (int a = 0; a < n; a++) {
        double wa = w ? w[a] : 1.0;
        if (wa > 0 && !finite3(targets[a]))
            return poise_error_set(err, "marker fit: target %d is not finite", a);
        F.sw[a] = wa > 0 ? std::sqrt(wa) : 0.0;
        F.target[a] = wa > 0 ? targets[a] : poise_vec3{0, 0, 0};
        F.off[a] = offsets ? offsets[a] : poise_vec3{0, 0, 0};
        active += wa > 0;
    }
    if (active < 1) return poise_error_set(err, "marker fit: no marker with a positive weight");
    double *x = S->x;
    poise_ceres::pose_to_params(*pose, x, &F.q0);
    for (int i = 0; i < kAngles; i++) {
        F.start[i] = x[6 + i];
        F.w[i] = o.angle_damping ? o.angle_damping[i] : o.damping;
    }
    ceres::Solver::Options so;
    poise_ceres::base_options(o, &so);
    so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    // Levenberg-Marquardt already scales its damping by diag(J^T J); Ceres'
    // extra column scaling changed nothing measurable but cost 3-8% of the
    // time (ScaleColumns, SquaredColumnNorm on the 117 x 48 Jacobian).
    so.jacobi_scaling = false;
    // A warm start also starts from the trust region the last solve ended with
    // (a frame like the last is as hard as the last): from 1e8 every solve
    // first spent ~6 rejected steps shrinking it on rigs with directions the
    // markers barely see (Mixamo, CMU).
    if (!o.cold_start && S->radius > 0)
        so.initial_trust_region_radius =
            std::min(so.initial_trust_region_radius, std::max(1.0, S->radius));
    ceres::Solver::Summary s;
    int iterations = 0;
    signed char held_local[POISE_DOF_COUNT] = {0};
    S->solve_with_limits(so, held ? held : held_local, &s, &iterations);
    if (!s.IsSolutionUsable())
        return poise_error_set(err, "marker fit: Ceres failed: %s", s.message.c_str());
    params_to_pose(x, F.q0, pose);
    poise_ceres::fill_summary(s, poise_ceres::seconds_since(t0), summary);
    if (summary) summary->iterations = iterations;
    return 0;
}

extern "C" int poise_ceres_fit_markers(const poise_body *body, const poise_ceres_marker *markers,
                                       const poise_vec3 *offsets, int n, const poise_vec3 *targets,
                                       const double *w, const poise_ceres_options *opt,
                                       poise_pose *pose, signed char *held,
                                       poise_ceres_summary *summary, poise_error *err) {
    int active = 0;
    for (int i = 0; i < n; i++)
        active += !w || w[i] > 0;
    if (active < 1) return poise_error_set(err, "marker fit: no marker with a positive weight");
    poise_ceres_marker_solver *S;
    if (poise_ceres_marker_solver_new(body, markers, n, &S, err)) return -1;
    int rc = poise_ceres_marker_solver_solve(S, offsets, targets, w, opt, pose, held, summary, err);
    poise_ceres_marker_solver_free(S);
    return rc;
}

// ---- subject calibration: one Gauss-Newton step of the marker offsets ----
//
// The joint problem over k poses p_f and the offsets o is
//   sum_f |r_f(p_f, o)|^2 + prior^2 |o|^2,  r_f = X(p_f)(local + o) - y_f.
// With every pose at its optimum for the current offsets, eliminating the pose
// steps from the joint Gauss-Newton system (a Schur complement, frame by frame)
// leaves the offsets' reduced system
//   [sum_f (B^T B - C_f^T H_f^-1 C_f) + prior^2 I] do = -(sum_f B^T r_f + prior^2 o),
// with A_f = dr/dp (free DOFs), B = dr/do (R_joint per marker), H_f = A^T A +
// damping^2 on the angles and C_f = A^T B. Unlike the offsets-only closed form
// (poses held), it accounts for the poses following the offsets, so the
// alternation converges in a few rounds instead of creeping along the
// pose/offset valley (measured: 0.2 mm per round after 12 rounds on Bandai).
// Pose-block damping inside the Schur complement (metres of residual per
// radian, squared): 0.1, a hundred times the pose solves' 1e-3, so pose
// directions the markers barely see do not let near-null offset directions
// into the step (at 1e-3 the steps ran away by metres on Bandai). 0.01 fitted
// the markers a little better still (CMU 131_01 1.4 vs 1.8 mm median) but the
// restyle of its fit then failed to balance on some frames and popped
// (tests/unit/test_restyle.c); 0.1 keeps it at 0 pops.
constexpr double kSchurPoseDamping2 = 1e-2;

extern "C" int poise_ceres_marker_offset_step(const poise_body *body,
                                              const poise_ceres_marker *markers, int n, int k,
                                              const poise_pose *poses, const poise_vec3 *targets,
                                              const signed char *held, double damping, double prior,
                                              double lm, poise_vec3 *offsets, double *moved_m,
                                              poise_error *err) {
    if (n < 1 || k < 1) return poise_error_set(err, "offset step: %d markers, %d frames", n, k);
    const int no = 3 * n;
    Eigen::MatrixXd S = Eigen::MatrixXd::Identity(no, no) * (prior * prior);
    Eigen::VectorXd g(no);
    for (int a = 0; a < n; a++)
        for (int c = 0; c < 3; c++)
            g[3 * a + c] = prior * prior * (&offsets[a].x)[c];
    Eigen::MatrixXd A(no, POISE_DOF_COUNT), C(POISE_DOF_COUNT, no),
        H(POISE_DOF_COUNT, POISE_DOF_COUNT);
    std::vector<double> J(3 * POISE_DOF_COUNT);
    for (int f = 0; f < k; f++) {
        const poise_pose &pose = poses[f];
        poise_fk fk;
        poise_fk_compute(body, &pose, &fk);
        const signed char *h = held ? held + static_cast<size_t>(f) * POISE_DOF_COUNT : nullptr;
        for (int a = 0; a < n; a++) {
            const poise_xform &X = fk.joint[markers[a].joint];
            poise_vec3 p = poise_xform_apply(X, poise_v3_add(markers[a].local, offsets[a]));
            poise_vec3 y = targets[static_cast<size_t>(f) * n + a];
            if (!finite3(y) || !finite3(p))
                return poise_error_set(err, "offset step: frame %d marker %d not finite", f, a);
            poise_fk_jacobian(body, &pose, &fk, markers[a].joint, p, J.data());
            poise_mat3 R = poise_quat_to_mat3(X.rot);
            poise_vec3 r = poise_v3_sub(p, y);
            for (int row = 0; row < 3; row++)
                for (int d = 0; d < POISE_DOF_COUNT; d++)
                    A(3 * a + row, d) = (h && h[d]) ? 0.0 : J[row * POISE_DOF_COUNT + d];
            // B^T B = R^T R = I per marker; B^T r = R^T r.
            for (int c = 0; c < 3; c++) {
                S(3 * a + c, 3 * a + c) += 1.0;
                g[3 * a + c] += R.m[c] * r.x + R.m[3 + c] * r.y + R.m[6 + c] * r.z;
            }
            // C = A^T B: the marker's 3 rows of A times R.
            for (int d = 0; d < POISE_DOF_COUNT; d++)
                for (int c = 0; c < 3; c++)
                    C(d, 3 * a + c) = A(3 * a, d) * R.m[c] + A(3 * a + 1, d) * R.m[3 + c] +
                                      A(3 * a + 2, d) * R.m[6 + c];
        }
        H.noalias() = A.transpose() * A;
        for (int d = 6; d < POISE_DOF_COUNT; d++)
            H(d, d) += (h && h[d]) ? 1.0 : std::max(damping * damping, kSchurPoseDamping2);
        for (int d = 0; d < 6; d++)
            H(d, d) += 1e-12;
        Eigen::LDLT<Eigen::MatrixXd> ldlt(H);
        S.noalias() -= C.transpose() * ldlt.solve(C);
    }
    S.diagonal() *= 1.0 + lm;
    Eigen::VectorXd step = S.ldlt().solve(-g);
    if (!step.allFinite()) return poise_error_set(err, "offset step: singular system");
    double moved = 0;
    for (int a = 0; a < n; a++) {
        poise_vec3 d = {step[3 * a], step[3 * a + 1], step[3 * a + 2]};
        moved = std::max(moved, poise_v3_norm(d));
        offsets[a] = poise_v3_add(offsets[a], d);
    }
    if (moved_m) *moved_m = moved;
    return 0;
}
