// The clip smoother (fit/poise/fit_ceres.h, poise_ceres_smooth_corners): the
// poses of a run of frames solved jointly from their tag corners and the
// second difference between neighbours, the same terms the frame-by-frame
// tracking solves greedily (each frame against its past only). One pose block
// per frame; the Hessian is block-banded (a frame meets the two on each side),
// which Ceres' sparse Cholesky factors in time linear in the run's length.
#include <ceres/rotation.h>

#include <memory>
#include <vector>

#include "ceres_internal.hh"

namespace {

using poise_ceres::CornerCost;
using poise_ceres::FkCache;
using poise_ceres::params_to_pose;

// Root orientation of one frame's parameters: exp(r) q0, as Ceres' (w, x, y, z).
template <typename T> void frame_rotation(const T *x, const poise_quat &q0, T q[4]) {
    T e[4];
    ceres::AngleAxisToQuaternion(x + 3, e);
    const T c[4] = {T(q0.w), T(q0.x), T(q0.y), T(q0.z)};
    ceres::QuaternionProduct(e, c, q);
}

// w * (x[f-1] - 2 x[f] + x[f+1]) on the root position and the angles; for the
// root orientation, w * (log(q[f+1] q[f]^-1) - log(q[f] q[f-1]^-1)): the change
// of the world-frame angular step, which is what the frame-by-frame solve's
// prediction (the last step repeated) penalises.
struct SecondDifference3 {
    SecondDifference3(const poise_quat &a, const poise_quat &b, const poise_quat &c, double w)
        : w_(w) {
        q0_[0] = a, q0_[1] = b, q0_[2] = c;
    }
    template <typename T> bool operator()(const T *a, const T *b, const T *c, T *r) const {
        for (int i = 0; i < POISE_DOF_COUNT; i++)
            if (i < 3 || i >= 6) r[i] = T(w_) * (a[i] - T(2) * b[i] + c[i]);
        T qa[4], qb[4], qc[4];
        frame_rotation(a, q0_[0], qa);
        frame_rotation(b, q0_[1], qb);
        frame_rotation(c, q0_[2], qc);
        const T ia[4] = {qa[0], -qa[1], -qa[2], -qa[3]}, ib[4] = {qb[0], -qb[1], -qb[2], -qb[3]};
        T s1[4], s2[4], d1[3], d2[3];
        ceres::QuaternionProduct(qb, ia, s1);
        ceres::QuaternionProduct(qc, ib, s2);
        ceres::QuaternionToAngleAxis(s1, d1);
        ceres::QuaternionToAngleAxis(s2, d2);
        for (int i = 0; i < 3; i++)
            r[3 + i] = T(w_) * (d2[i] - d1[i]);
        return true;
    }
    poise_quat q0_[3];
    double w_;
};

// w * (x[f+2] - 3 x[f+1] + 3 x[f] - x[f-1]) on the root position and the
// angles, and for the root orientation the second difference of its three
// angular steps: the third difference (jerk) of SecondDifference3's terms.
struct ThirdDifference4 {
    ThirdDifference4(const poise_quat *q0, double w) : w_(w) {
        for (int i = 0; i < 4; i++)
            q0_[i] = q0[i];
    }
    template <typename T>
    bool operator()(const T *a, const T *b, const T *c, const T *d, T *r) const {
        for (int i = 0; i < POISE_DOF_COUNT; i++)
            if (i < 3 || i >= 6) r[i] = T(w_) * (d[i] - T(3) * c[i] + T(3) * b[i] - a[i]);
        const T *x[4] = {a, b, c, d};
        T q[4][4], step[3][3];
        for (int k = 0; k < 4; k++)
            frame_rotation(x[k], q0_[k], q[k]);
        for (int k = 0; k < 3; k++) {
            const T inv[4] = {q[k][0], -q[k][1], -q[k][2], -q[k][3]};
            T s[4];
            ceres::QuaternionProduct(q[k + 1], inv, s);
            ceres::QuaternionToAngleAxis(s, step[k]);
        }
        for (int i = 0; i < 3; i++)
            r[3 + i] = T(w_) * (step[2][i] - T(2) * step[1][i] + step[0][i]);
        return true;
    }
    poise_quat q0_[4];
    double w_;
};

// Each frame's part in bridging a gap (a run of frames without a corner, with
// a frame that has corners or is held on each side, within the run).
enum FrameRole { kObserved, kGap, kGapEdge };

std::vector<FrameRole> frame_roles(const int *frame_of, int n, int k, int nconst, int reach) {
    std::vector<int> corners(static_cast<size_t>(k), 0);
    for (int i = 0; i < n; i++)
        corners[frame_of[i]]++;
    auto known = [&](int f) { return f < nconst || corners[f] > 0; };
    std::vector<FrameRole> role(static_cast<size_t>(k), kObserved);
    for (int f = 0; f < k;) {
        if (known(f)) {
            f++;
            continue;
        }
        int end = f;
        while (end < k && !known(end))
            end++;
        // Open at the run's end (nothing after it within the run): left to the
        // second difference and the start prior (the next run, which overlaps
        // this one's last frames, sees its far side).
        if (f > 0 && end < k) {
            for (int g = f; g < end; g++)
                role[g] = kGap;
            for (int g = std::max(0, f - reach); g < f; g++)
                role[g] = kGapEdge;
            for (int g = end; g < std::min(k, end + reach); g++)
                role[g] = kGapEdge;
        }
        f = end;
    }
    return role;
}

// w * (x - start) on the angles, and on the neck twist the rest prior of the
// frame-by-frame solve: what holds a direction no corner and no neighbour sees.
class StartPrior : public ceres::SizedCostFunction<POISE_ANGLE_COUNT, POISE_DOF_COUNT> {
  public:
    StartPrior(const double *start, double w, int rest_dof, double rest_w)
        : w_(w), rest_dof_(rest_dof), rest_w_(rest_w) {
        std::memcpy(s_, start + 6, sizeof s_);
    }
    bool Evaluate(double const *const *p, double *r, double **J) const override {
        for (int i = 0; i < POISE_ANGLE_COUNT; i++)
            r[i] = i + 6 == rest_dof_ ? rest_w_ * p[0][6 + i] : w_ * (p[0][6 + i] - s_[i]);
        if (J && J[0]) {
            std::memset(J[0], 0, sizeof(double) * POISE_ANGLE_COUNT * POISE_DOF_COUNT);
            for (int i = 0; i < POISE_ANGLE_COUNT; i++)
                J[0][i * POISE_DOF_COUNT + 6 + i] = i + 6 == rest_dof_ ? rest_w_ : w_;
        }
        return true;
    }

  private:
    double s_[POISE_ANGLE_COUNT];
    double w_;
    int rest_dof_;
    double rest_w_;
};

// Sets frame f's manifold from its fixed DOFs (none: plain; all: constant).
void apply_fixed(ceres::Problem *problem, double *x, const std::vector<int> &fixed) {
    if (fixed.size() == POISE_DOF_COUNT) {
        problem->SetParameterBlockConstant(x);
        return;
    }
    if (problem->IsParameterBlockConstant(x)) problem->SetParameterBlockVariable(x);
    problem->SetManifold(x, fixed.empty() ? nullptr
                                          : new ceres::SubsetManifold(POISE_DOF_COUNT, fixed));
}

} // namespace

extern "C" int poise_ceres_smooth_corners(const poise_body *body, const poise_camera *cameras,
                                          const poise_ceres_corner *corners, const int *frame_of,
                                          int n, int k, int nconst, const unsigned char *hold,
                                          double huber_px, double smooth, double gap_jerk,
                                          int gap_reach, const poise_ceres_options *opt,
                                          poise_pose *poses, poise_ceres_summary *summary,
                                          poise_error *err) {
    poise_ceres::quiet();
    auto t0 = std::chrono::steady_clock::now();
    if (k < 1 || nconst < 0 || nconst > k) return poise_error_set(err, "clip smoother: bad frames");
    if (!(gap_jerk >= 0) || gap_reach < 0)
        return poise_error_set(err, "clip smoother: bad gap weight or reach");
    poise_ceres_options o = poise_ceres::options_or_default(opt);
    std::vector<double> x(static_cast<size_t>(k) * POISE_DOF_COUNT);
    std::vector<FkCache> cache(static_cast<size_t>(k));
    auto X = [&](int f) { return &x[static_cast<size_t>(f) * POISE_DOF_COUNT]; };
    for (int f = 0; f < k; f++) {
        cache[f].body = body;
        poise_ceres::pose_to_params(poses[f], X(f), &cache[f].q0);
    }
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    ceres::HuberLoss loss(huber_px);
    for (int f = 0; f < k; f++)
        problem.AddParameterBlock(X(f), POISE_DOF_COUNT);
    for (int i = 0; i < n; i++) {
        int f = frame_of[i];
        if (f < 0 || f >= k) return poise_error_set(err, "clip smoother: bad frame index");
        if (!std::isfinite(corners[i].px[0]) || !std::isfinite(corners[i].px[1]))
            return poise_error_set(err, "clip smoother: corner %d is not finite", i);
        problem.AddResidualBlock(new CornerCost(&cache[f], &cameras[corners[i].camera], corners[i]),
                                 huber_px > 0 ? &loss : nullptr, X(f));
    }
    // Gaps: the third difference over every window that reaches into one
    // (gap_jerk > 0). Their observed edges (gap_reach frames each side) drop
    // the second difference, whose zero-acceleration pull would otherwise
    // meet the gap's ends; the gap's own frames keep it beside the third.
    std::vector<FrameRole> role = gap_jerk > 0 ? frame_roles(frame_of, n, k, nconst, gap_reach)
                                               : std::vector<FrameRole>(k, kObserved);
    auto bridging = [&](int f) { return role[f] != kObserved; };
    for (int f = 1; f + 2 < k; f++) {
        if (!(role[f] == kGap || role[f + 1] == kGap || (bridging(f) && bridging(f + 1)))) continue;
        const poise_quat q0[4] = {cache[f - 1].q0, cache[f].q0, cache[f + 1].q0, cache[f + 2].q0};
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<ThirdDifference4, POISE_DOF_COUNT, POISE_DOF_COUNT,
                                            POISE_DOF_COUNT, POISE_DOF_COUNT, POISE_DOF_COUNT>(
                new ThirdDifference4(q0, gap_jerk)),
            nullptr, X(f - 1), X(f), X(f + 1), X(f + 2));
    }
    for (int f = 1; f + 1 < k; f++) {
        if (role[f] == kGapEdge) continue;
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<SecondDifference3, POISE_DOF_COUNT, POISE_DOF_COUNT,
                                            POISE_DOF_COUNT, POISE_DOF_COUNT>(
                new SecondDifference3(cache[f - 1].q0, cache[f].q0, cache[f + 1].q0, smooth)),
            nullptr, X(f - 1), X(f), X(f + 1));
    }
    // The damping of the frame-by-frame solve, per metre at ~1000 px per metre.
    // Not in a gap: its neighbours hold it, and the damping would pull it to
    // the linear interpolation it starts from.
    const double prior_w = o.damping * 1000.0;
    for (int f = nconst; f < k; f++)
        if (role[f] != kGap)
            problem.AddResidualBlock(
                new StartPrior(X(f), prior_w, o.hold_neck_twist ? POISE_DOF_NECK_Y : -1, 20.0),
                nullptr, X(f));
    // Fixed DOFs per frame: the caller's hold, then the limits' active set (an
    // angle that leaves its range is clamped and held; one the data pull back
    // inside is released), as poise_ceres_solve_pose_with_limits does per frame.
    std::vector<signed char> lim(static_cast<size_t>(k) * POISE_DOF_COUNT, 0);
    auto fixed_of = [&](int f) {
        std::vector<int> v;
        for (int d = 0; d < POISE_DOF_COUNT; d++)
            if (f < nconst || (hold && hold[static_cast<size_t>(f) * POISE_DOF_COUNT + d]) ||
                lim[static_cast<size_t>(f) * POISE_DOF_COUNT + d])
                v.push_back(d);
        return v;
    };
    ceres::Solver::Options so;
    poise_ceres::base_options(o, &so);
    // Sparse Cholesky of the block-banded normal equations (CGNR with a Jacobi
    // preconditioner took 2x as long on studio4's 120-frame runs).
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    // One thread: FkCache is not locked, and Ceres' threaded sums change order
    // from run to run (the Cholesky, most of the time, is single-threaded
    // anyway).
    so.num_threads = 1;
    ceres::Solver::Summary s;
    int iterations = 0;
    for (int round = 0; round < 4; round++) {
        for (int f = 0; f < k; f++) {
            std::vector<int> fx = fixed_of(f);
            for (int d : fx) {
                signed char l = lim[static_cast<size_t>(f) * POISE_DOF_COUNT + d];
                if (!l) continue;
                double lo, hi;
                poise_dof_limits(d, &lo, &hi);
                X(f)[d] = l < 0 ? lo : hi;
            }
            apply_fixed(&problem, X(f), fx);
        }
        ceres::Solve(so, &problem, &s);
        iterations += static_cast<int>(s.iterations.size());
        if (!s.IsSolutionUsable())
            return poise_error_set(err, "clip smoother: Ceres failed: %s", s.message.c_str());
        bool changed = false;
        for (int f = nconst; f < k; f++)
            for (int d = 6; d < POISE_DOF_COUNT; d++) {
                double lo, hi;
                poise_dof_limits(d, &lo, &hi);
                signed char &l = lim[static_cast<size_t>(f) * POISE_DOF_COUNT + d];
                if (X(f)[d] < lo - 1e-9) l = -1, changed = true;
                if (X(f)[d] > hi + 1e-9) l = 1, changed = true;
            }
        if (changed) continue;
        // Release held limits the data pull back inside.
        bool any = false;
        for (signed char l : lim)
            any = any || l;
        if (!any) break;
        ceres::Problem::EvaluateOptions eo;
        for (int f = nconst; f < k; f++) {
            apply_fixed(&problem, X(f), std::vector<int>());
            eo.parameter_blocks.push_back(X(f));
        }
        double cost;
        std::vector<double> g;
        problem.Evaluate(eo, &cost, nullptr, &g, nullptr);
        for (int f = nconst; f < k; f++)
            for (int d = 6; d < POISE_DOF_COUNT; d++) {
                signed char &l = lim[static_cast<size_t>(f) * POISE_DOF_COUNT + d];
                double gd = g[static_cast<size_t>(f - nconst) * POISE_DOF_COUNT + d];
                if ((l > 0 && gd > 0) || (l < 0 && gd < 0)) l = 0, changed = true;
            }
        if (!changed) break;
    }
    for (int f = nconst; f < k; f++) {
        for (int d = 6; d < POISE_DOF_COUNT; d++) {
            double lo, hi;
            poise_dof_limits(d, &lo, &hi);
            X(f)[d] = std::min(hi, std::max(lo, X(f)[d]));
        }
        params_to_pose(X(f), cache[f].q0, &poses[f]);
    }
    poise_ceres::fill_summary(s, poise_ceres::seconds_since(t0), summary);
    if (summary) summary->iterations = iterations;
    return 0;
}
