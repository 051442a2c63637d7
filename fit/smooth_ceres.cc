// The clip smoother (fit/poise/fit_ceres.h, poise_ceres_smooth_corners): the
// poses of a run of frames solved jointly from their tag corners and the
// second difference between neighbours, the same terms the frame-by-frame
// tracking solves greedily (each frame against its past only). Each frame's
// 48 DOFs are 7 parameter blocks, one per limb chain (kGroupStart), so a
// corner's Jacobian covers only the chains it hangs from and each smoothness
// term only its own chain; the Hessian is block-banded (a frame meets the two
// on each side), which Ceres' sparse Cholesky factors in time linear in the
// run's length.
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

// The parameter blocks of one frame: contiguous ranges of its 48 DOFs, one
// per chain (poise/body.h orders the DOFs chain by chain). One 48-DOF block
// made Ceres form every corner's 48 x 48 share of J'J and the second
// difference's 144 x 144: 45 % of the smoother's time on studio4.
constexpr int kGroups = 7;
constexpr int kGroupStart[kGroups + 1] = {
    POISE_DOF_ROOT_TX,    POISE_DOF_ABDOMEN_X, POISE_DOF_NECK_X,  POISE_DOF_COLLAR_L_Y,
    POISE_DOF_COLLAR_R_Y, POISE_DOF_HIP_L_X,   POISE_DOF_HIP_R_X, POISE_DOF_COUNT};
constexpr int group_size(int g) {
    return kGroupStart[g + 1] - kGroupStart[g];
}
constexpr int kRootSize = group_size(0);
static_assert(kRootSize == 6, "the root group is the root position and rotation");

int group_of_dof(int d) {
    int g = 0;
    while (d >= kGroupStart[g + 1])
        g++;
    return g;
}

// The groups whose DOFs move a joint: its ancestors' and its own (the root's
// always).
unsigned joint_groups(int joint) {
    unsigned m = 1u;
    for (int a = joint; a >= 0; a = poise_joint_parent(a))
        for (int axis = 0; axis < 3; axis++) {
            int d = poise_joint_dof(a, axis);
            if (d >= 0) m |= 1u << group_of_dof(d);
        }
    return m;
}

// One frame's parameters gathered from its group blocks, for the FK cache its
// corners share. A corner writes only its own groups; the others may hold an
// earlier evaluation's values, which move no joint the corner hangs from.
struct FrameState {
    FkCache cache;
    double x[POISE_DOF_COUNT];
};

// CornerCost on a frame's group blocks: the groups its joint hangs from.
class GroupedCornerCost : public ceres::CostFunction {
  public:
    GroupedCornerCost(FrameState *frame, const poise_camera *cam, const poise_ceres_corner &c)
        : frame_(frame), corner_(&frame->cache, cam, c) {
        set_num_residuals(2);
        unsigned m = joint_groups(c.joint);
        for (int g = 0; g < kGroups; g++)
            if (m >> g & 1) {
                group_[ngroups_++] = g;
                mutable_parameter_block_sizes()->push_back(group_size(g));
            }
    }
    // The blocks to pass to AddResidualBlock, from the frame's parameters x.
    std::vector<double *> blocks(double *x) const {
        std::vector<double *> b;
        for (int i = 0; i < ngroups_; i++)
            b.push_back(x + kGroupStart[group_[i]]);
        return b;
    }
    bool Evaluate(double const *const *p, double *r, double **J) const override {
        bool jac = false;
        for (int i = 0; i < ngroups_; i++) {
            int g = group_[i];
            std::memcpy(frame_->x + kGroupStart[g], p[i], sizeof(double) * group_size(g));
            jac = jac || (J && J[i]);
        }
        const double *x = frame_->x;
        double J48[2 * POISE_DOF_COUNT], *Jx[1] = {J48};
        if (!corner_.Evaluate(&x, r, jac ? Jx : nullptr)) return false;
        if (!jac) return true;
        for (int i = 0; i < ngroups_; i++) {
            if (!J[i]) continue;
            int g = group_[i], n = group_size(g);
            for (int row = 0; row < 2; row++)
                std::memcpy(J[i] + row * n, J48 + row * POISE_DOF_COUNT + kGroupStart[g],
                            sizeof(double) * n);
        }
        return true;
    }

  private:
    FrameState *frame_;
    CornerCost corner_;
    int group_[kGroups];
    int ngroups_ = 0;
};

// w * sum_k c_k x_k over consecutive frames' blocks of one group of angles:
// (1, -2, 1) the second difference, (-1, 3, -3, 1) the third.
class AngleDifference : public ceres::CostFunction {
  public:
    AngleDifference(int size, std::vector<double> c, double w)
        : size_(size), c_(std::move(c)), w_(w) {
        set_num_residuals(size);
        for (size_t k = 0; k < c_.size(); k++)
            mutable_parameter_block_sizes()->push_back(size);
    }
    bool Evaluate(double const *const *p, double *r, double **J) const override {
        for (int i = 0; i < size_; i++) {
            double v = 0;
            for (size_t k = 0; k < c_.size(); k++)
                v += c_[k] * p[k][i];
            r[i] = w_ * v;
        }
        if (J)
            for (size_t k = 0; k < c_.size(); k++) {
                if (!J[k]) continue;
                std::memset(J[k], 0, sizeof(double) * size_ * size_);
                for (int i = 0; i < size_; i++)
                    J[k][i * size_ + i] = w_ * c_[k];
            }
        return true;
    }

  private:
    int size_;
    std::vector<double> c_;
    double w_;
};

// The root group's second difference: w * (x[f-1] - 2 x[f] + x[f+1]) on the
// position; for the orientation, w * (log(q[f+1] q[f]^-1) - log(q[f]
// q[f-1]^-1)): the change of the world-frame angular step, which is what the
// frame-by-frame solve's prediction (the last step repeated) penalises.
struct RootSecondDifference {
    RootSecondDifference(const poise_quat &a, const poise_quat &b, const poise_quat &c, double w)
        : w_(w) {
        q0_[0] = a, q0_[1] = b, q0_[2] = c;
    }
    template <typename T> bool operator()(const T *a, const T *b, const T *c, T *r) const {
        for (int i = 0; i < 3; i++)
            r[i] = T(w_) * (a[i] - T(2) * b[i] + c[i]);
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

// The root group's third difference (jerk): w * (x[f+2] - 3 x[f+1] + 3 x[f] -
// x[f-1]) on the position, and the second difference of the orientation's
// three angular steps.
struct RootThirdDifference {
    RootThirdDifference(const poise_quat *q0, double w) : w_(w) {
        for (int i = 0; i < 4; i++)
            q0_[i] = q0[i];
    }
    template <typename T>
    bool operator()(const T *a, const T *b, const T *c, const T *d, T *r) const {
        for (int i = 0; i < 3; i++)
            r[i] = T(w_) * (d[i] - T(3) * c[i] + T(3) * b[i] - a[i]);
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
            // Edges are observed (or held) frames only: between two gaps
            // closer than reach, the frames between them.
            for (int g = std::max(0, f - reach); g < f; g++)
                if (known(g)) role[g] = kGapEdge;
            for (int g = end; g < std::min(k, end + reach); g++)
                if (known(g)) role[g] = kGapEdge;
        }
        f = end;
    }
    return role;
}

// w * (x - start) on one group of angles, and on the neck twist the rest
// prior of the frame-by-frame solve: what holds a direction no corner and no
// neighbour sees.
class StartPrior : public ceres::CostFunction {
  public:
    StartPrior(int group, const double *start, double w, int rest_dof, double rest_w)
        : first_(kGroupStart[group]), size_(group_size(group)), w_(w), rest_dof_(rest_dof),
          rest_w_(rest_w) {
        std::memcpy(s_, start + first_, sizeof(double) * size_);
        set_num_residuals(size_);
        mutable_parameter_block_sizes()->push_back(size_);
    }
    bool Evaluate(double const *const *p, double *r, double **J) const override {
        for (int i = 0; i < size_; i++)
            r[i] = first_ + i == rest_dof_ ? rest_w_ * p[0][i] : w_ * (p[0][i] - s_[i]);
        if (J && J[0]) {
            std::memset(J[0], 0, sizeof(double) * size_ * size_);
            for (int i = 0; i < size_; i++)
                J[0][i * size_ + i] = first_ + i == rest_dof_ ? rest_w_ : w_;
        }
        return true;
    }

  private:
    double s_[POISE_DOF_COUNT];
    int first_, size_;
    double w_;
    int rest_dof_;
    double rest_w_;
};

// Sets the manifolds of frame x's group blocks from its fixed DOFs (a group
// with none: plain; with all: constant).
void apply_fixed(ceres::Problem *problem, double *x, const std::vector<int> &fixed) {
    for (int g = 0; g < kGroups; g++) {
        std::vector<int> in;
        for (int d : fixed)
            if (group_of_dof(d) == g) in.push_back(d - kGroupStart[g]);
        double *b = x + kGroupStart[g];
        if (static_cast<int>(in.size()) == group_size(g)) {
            problem->SetParameterBlockConstant(b);
            continue;
        }
        if (problem->IsParameterBlockConstant(b)) problem->SetParameterBlockVariable(b);
        problem->SetManifold(b,
                             in.empty() ? nullptr : new ceres::SubsetManifold(group_size(g), in));
    }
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
    std::vector<FrameState> frame(static_cast<size_t>(k));
    auto X = [&](int f) { return &x[static_cast<size_t>(f) * POISE_DOF_COUNT]; };
    auto Q0 = [&](int f) { return frame[f].cache.q0; };
    for (int f = 0; f < k; f++) {
        frame[f].cache.body = body;
        poise_ceres::pose_to_params(poses[f], X(f), &frame[f].cache.q0);
        std::memcpy(frame[f].x, X(f), sizeof frame[f].x);
    }
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    ceres::HuberLoss loss(huber_px);
    for (int f = 0; f < k; f++)
        for (int g = 0; g < kGroups; g++)
            problem.AddParameterBlock(X(f) + kGroupStart[g], group_size(g));
    for (int i = 0; i < n; i++) {
        int f = frame_of[i];
        if (f < 0 || f >= k) return poise_error_set(err, "clip smoother: bad frame index");
        if (!std::isfinite(corners[i].px[0]) || !std::isfinite(corners[i].px[1]))
            return poise_error_set(err, "clip smoother: corner %d is not finite", i);
        auto *cost = new GroupedCornerCost(&frame[f], &cameras[corners[i].camera], corners[i]);
        problem.AddResidualBlock(cost, huber_px > 0 ? &loss : nullptr, cost->blocks(X(f)));
    }
    // Gaps: the third difference over every window that reaches into one
    // (gap_jerk > 0). Their observed edges (gap_reach frames each side) drop
    // the second difference, whose zero-acceleration pull would otherwise
    // meet the gap's ends; the gap's own frames keep it beside the third.
    std::vector<FrameRole> role = gap_jerk > 0 ? frame_roles(frame_of, n, k, nconst, gap_reach)
                                               : std::vector<FrameRole>(k, kObserved);
    auto bridging = [&](int f) { return role[f] != kObserved; };
    // Per group: the root's through autodiff (its orientation), the angles'
    // linear.
    auto add_difference = [&](int f0, int nf, double w) {
        const bool third = nf == 4;
        const std::vector<double> c =
            third ? std::vector<double>{-1, 3, -3, 1} : std::vector<double>{1, -2, 1};
        ceres::CostFunction *root;
        if (third) {
            const poise_quat q0[4] = {Q0(f0), Q0(f0 + 1), Q0(f0 + 2), Q0(f0 + 3)};
            root = new ceres::AutoDiffCostFunction<RootThirdDifference, kRootSize, kRootSize,
                                                   kRootSize, kRootSize, kRootSize>(
                new RootThirdDifference(q0, w));
        } else {
            root = new ceres::AutoDiffCostFunction<RootSecondDifference, kRootSize, kRootSize,
                                                   kRootSize, kRootSize>(
                new RootSecondDifference(Q0(f0), Q0(f0 + 1), Q0(f0 + 2), w));
        }
        for (int g = 0; g < kGroups; g++) {
            std::vector<double *> b;
            for (int i = 0; i < nf; i++)
                b.push_back(X(f0 + i) + kGroupStart[g]);
            problem.AddResidualBlock(g == 0 ? root : new AngleDifference(group_size(g), c, w),
                                     nullptr, b);
        }
    };
    for (int f = 1; f + 2 < k; f++)
        if (role[f] == kGap || role[f + 1] == kGap || (bridging(f) && bridging(f + 1)))
            add_difference(f - 1, 4, gap_jerk);
    for (int f = 1; f + 1 < k; f++)
        if (role[f] != kGapEdge) add_difference(f - 1, 3, smooth);
    // The damping of the frame-by-frame solve, per metre at ~1000 px per metre.
    // Not in a gap: its neighbours hold it, and the damping would pull it to
    // the linear interpolation it starts from.
    const double prior_w = o.damping * 1000.0;
    for (int f = nconst; f < k; f++)
        if (role[f] != kGap)
            for (int g = 1; g < kGroups; g++)
                problem.AddResidualBlock(new StartPrior(g, X(f), prior_w,
                                                        o.hold_neck_twist ? POISE_DOF_NECK_Y : -1,
                                                        20.0),
                                         nullptr, X(f) + kGroupStart[g]);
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
            for (int g = 0; g < kGroups; g++)
                eo.parameter_blocks.push_back(X(f) + kGroupStart[g]);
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
        params_to_pose(X(f), Q0(f), &poses[f]);
    }
    poise_ceres::fill_summary(s, poise_ceres::seconds_since(t0), summary);
    if (summary) summary->iterations = iterations;
    return 0;
}
