// Subject calibration from tag corners (fit/poise/fit_ceres.h): the bone
// lengths given tag placements (poise_ceres_calibrate_bones), and one problem
// of many frames' poses, the lengths and every tag's placement
// (poise_ceres_calibrate_subject; docs/fitting.md, fit7-fit9). Same camera
// model and Jacobians as corners_ceres.cc.
#include <algorithm>
#include <cstring>
#include <memory>
#include <system_error>
#include <thread>
#include <vector>

#include "ceres_internal.hh"
#include "poise/camera.h"

using poise_ceres::chain_projection;
using poise_ceres::left_jacobian;
using poise_ceres::params_to_pose;
using poise_ceres::quat_log;
using poise_ceres::RestPrior;
using poise_ceres::root_columns_to_r;

extern "C" const int poise_ceres_calibrated_bones[POISE_CERES_CALIBRATED_BONES] = {
    POISE_BONE_LUMBAR,      POISE_BONE_SPINE,       POISE_BONE_THORAX,    POISE_BONE_NECK,
    POISE_BONE_CLAVICLE_L,  POISE_BONE_UPPER_ARM_L, POISE_BONE_FOREARM_L, POISE_BONE_CLAVICLE_R,
    POISE_BONE_UPPER_ARM_R, POISE_BONE_FOREARM_R,   POISE_BONE_PELVIS_L,  POISE_BONE_THIGH_L,
    POISE_BONE_SHANK_L,     POISE_BONE_PELVIS_R,    POISE_BONE_THIGH_R,   POISE_BONE_SHANK_R};

namespace {

const int *const kBones = poise_ceres_calibrated_bones;
// The child joint of each calibrated bone (the joint its length moves).
const int kBoneJoint[POISE_CERES_CALIBRATED_BONES] = {
    POISE_ABDOMEN, POISE_CHEST,      POISE_NECK,    POISE_HEAD,    POISE_SHOULDER_L, POISE_ELBOW_L,
    POISE_WRIST_L, POISE_SHOULDER_R, POISE_ELBOW_R, POISE_WRIST_R, POISE_HIP_L,      POISE_KNEE_L,
    POISE_ANKLE_L, POISE_HIP_R,      POISE_KNEE_R,  POISE_ANKLE_R};
constexpr int kNB = POISE_CERES_CALIBRATED_BONES;

// The calibration frames' poses as Ceres parameters (each root rotation
// relative to its frame's start rotation q0) and the calibrated bones'
// lengths: read from the caller's poses and body, written back after a solve.
struct PosesAndLengths {
    std::vector<double> x; // k x POISE_DOF_COUNT
    std::vector<poise_quat> q0;
    double len[kNB] = {};
    PosesAndLengths() = default;
    PosesAndLengths(const poise_body *body, const poise_pose *poses, int k)
        : x(static_cast<size_t>(k) * POISE_DOF_COUNT), q0(k) {
        for (int f = 0; f < k; f++)
            poise_ceres::pose_to_params(poses[f], frame(f), &q0[f]);
        for (int i = 0; i < kNB; i++)
            len[i] = poise_body_length(body, kBones[i]);
    }
    double *frame(int f) { return &x[static_cast<size_t>(f) * POISE_DOF_COUNT]; }
    void store(poise_body *body, poise_pose *poses) const {
        for (size_t f = 0; f < q0.size(); f++)
            params_to_pose(&x[f * POISE_DOF_COUNT], q0[f], &poses[f]);
        for (int i = 0; i < kNB; i++)
            poise_body_set_length(body, kBones[i], len[i], nullptr);
    }
};

bool is_ancestor_or_self(int a, int j) {
    for (; j >= 0; j = poise_joint_parent(j))
        if (j == a) return true;
    return false;
}

// FK of one calibration frame at the last (pose, lengths) seen, shared by that
// frame's corner blocks in both calibrations. Keyed on the parameter values, so
// any evaluation order is right; not locked: the solver must run on one thread
// (num_threads = 1; the two starts of poise_ceres_calibrate_subject each have
// their own frames). A frame's blocks are
// evaluated together (they are added frame by frame, and Schur elimination
// groups them by frame), so FK runs about once per frame and evaluation
// instead of once per corner (studio4: ~170 corners a frame).
struct CalibrationFrame {
    const poise_body *base;
    poise_quat q0;
    bool valid = false;
    double x[POISE_DOF_COUNT], len[kNB];
    poise_body body;
    poise_vec3 dir[kNB];
    poise_pose pose;
    poise_fk fk;
    void get(const double *p, const double *l) {
        if (valid && !std::memcmp(p, x, sizeof x) && !std::memcmp(l, len, sizeof len)) return;
        std::memcpy(x, p, sizeof x);
        std::memcpy(len, l, sizeof len);
        body = *base;
        for (int i = 0; i < kNB; i++) {
            poise_vec3 &o = body.offset[kBoneJoint[i]];
            dir[i] = poise_v3_normalize(o);
            o = poise_v3_scale(dir[i], l[i]);
        }
        params_to_pose(p, q0, &pose);
        poise_fk_compute(&body, &pose, &fk);
        valid = true;
    }
};

// The pose and length rows of a calibration corner's Jacobian, at world point w
// on `joint` of the frame: J0 (2 x 48, may be NULL) and J1 (2 x kNB, may be
// NULL). Jp: the projection's 2 x 3 Jacobian at w.
void calibration_jacobians(const CalibrationFrame &f, int joint, poise_vec3 w, const double Jp[6],
                           double *J0, double *J1) {
    if (J0) {
        double Jw[3 * POISE_DOF_COUNT], Jl[9];
        poise_fk_jacobian(&f.body, &f.pose, &f.fk, joint, w, Jw);
        left_jacobian(f.x + 3, Jl);
        root_columns_to_r(Jl, Jw);
        chain_projection(Jp, Jw, POISE_DOF_COUNT, J0);
    }
    if (J1) {
        double Jg[3 * kNB];
        for (int i = 0; i < kNB; i++) {
            poise_vec3 g{0, 0, 0};
            int cj = kBoneJoint[i];
            if (is_ancestor_or_self(cj, joint))
                g = poise_quat_rotate(f.fk.joint[poise_joint_parent(cj)].rot, f.dir[i]);
            Jg[i] = g.x, Jg[kNB + i] = g.y, Jg[2 * kNB + i] = g.z;
        }
        chain_projection(Jp, Jg, kNB, J1);
    }
}

// One corner with the pose and the bone lengths as parameters.
class BoneCornerCost : public ceres::SizedCostFunction<2, POISE_DOF_COUNT, kNB> {
  public:
    BoneCornerCost(CalibrationFrame *frame, const poise_camera *cam, const poise_ceres_corner &c)
        : frame_(frame), cam_(cam), c_(c) {}
    bool Evaluate(double const *const *p, double *r, double **J) const override {
        frame_->get(p[0], p[1]);
        poise_vec3 w = poise_xform_apply(frame_->fk.joint[c_.joint], c_.local);
        double px[2], Jp[6];
        if (poise_camera_project(cam_, w, px, J ? Jp : nullptr)) return false;
        r[0] = px[0] - c_.px[0];
        r[1] = px[1] - c_.px[1];
        if (J) calibration_jacobians(*frame_, c_.joint, w, Jp, J[0], J[1]);
        return true;
    }

  private:
    CalibrationFrame *frame_;
    const poise_camera *cam_;
    poise_ceres_corner c_;
};

// weight * (length - start) per calibrated bone: holds each length near its start
// body where the corners see it weakly (weights chosen at the call sites).
class LengthPrior : public ceres::SizedCostFunction<kNB, kNB> {
  public:
    LengthPrior(const double start[kNB], double weight) : weight_(weight) {
        std::memcpy(start_, start, sizeof start_);
    }
    bool Evaluate(double const *const *p, double *r, double **J) const override {
        for (int i = 0; i < kNB; i++)
            r[i] = weight_ * (p[0][i] - start_[i]);
        if (J && J[0])
            for (int i = 0; i < kNB * kNB; i++)
                J[0][i] = i % (kNB + 1) == 0 ? weight_ : 0.0;
        return true;
    }

  private:
    double start_[kNB];
    double weight_;
};

// Adds the length prior (weight in pixels per metre) and bounds each length to
// [0.5, 1.5] x its start.
void add_length_prior(ceres::Problem *problem, double len[kNB], double weight) {
    problem->AddResidualBlock(new LengthPrior(len, weight), nullptr, len);
    for (int i = 0; i < kNB; i++) {
        problem->SetParameterLowerBound(len, i, 0.5 * len[i] + 1e-4);
        problem->SetParameterUpperBound(len, i, 1.5 * len[i] + 1e-3);
    }
}

} // namespace

extern "C" int poise_ceres_calibrate_bones(poise_body *body, const poise_camera *cameras,
                                           const poise_ceres_corner *corners, const int *frame_of,
                                           int n, int k, double huber_px,
                                           const poise_ceres_options *opt, poise_pose *poses,
                                           poise_ceres_summary *summary, poise_error *err) {
    poise_ceres::quiet();
    auto t0 = std::chrono::steady_clock::now();
    if (n < 1 || k < 1) return poise_error_set(err, "bone calibration: no corners");
    poise_ceres_options o = poise_ceres::options_or_default(opt);
    PosesAndLengths v(body, poses, k);
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    ceres::HuberLoss loss(huber_px);
    poise_body base = *body;
    std::vector<CalibrationFrame> frames(k);
    for (int f = 0; f < k; f++)
        frames[f].base = &base, frames[f].q0 = v.q0[f];
    for (int i = 0; i < n; i++) {
        int f = frame_of[i];
        if (f < 0 || f >= k) return poise_error_set(err, "bone calibration: bad frame index");
        problem.AddResidualBlock(
            new BoneCornerCost(&frames[f], &cameras[corners[i].camera], corners[i]),
            huber_px > 0 ? &loss : nullptr, v.frame(f), v.len);
    }
    const bool rest_prior = o.hold_neck_twist != 0;
    for (int f = 0; f < k; f++) {
        double *xf = v.frame(f);
        if (!problem.HasParameterBlock(xf)) continue;
        poise_ceres::set_angle_bounds(&problem, xf);
        if (rest_prior) problem.AddResidualBlock(new RestPrior, nullptr, xf);
    }
    // Prior holding each length near its start: the corners leave some splits
    // free (no tag rides on the neck segment, so thorax vs neck length is seen
    // only as a sum); 1000 px per metre, i.e. 1 cm costs a 10 px corner miss,
    // negligible wherever the data do see the length.
    add_length_prior(&problem, v.len, 1000.0);
    ceres::Solver::Options so;
    poise_ceres::base_options(o, &so);
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    so.num_threads = 1; // CalibrationFrame: one evaluation at a time
    ceres::Solver::Summary s;
    ceres::Solve(so, &problem, &s);
    if (!s.IsSolutionUsable())
        return poise_error_set(err, "bone calibration: Ceres failed: %s", s.message.c_str());
    v.store(body, poses);
    poise_ceres::fill_summary(s, poise_ceres::seconds_since(t0), summary);
    return 0;
}

namespace {

// N corners of one tag seen by one camera in one frame, with the pose, the bone
// lengths and the tag's placement (rotation vector w on the left of the start
// rotation qt, translation) as parameters. A detection's 4 corners make one
// block of 8 residuals (the Huber loss then judges the detection as a whole):
// a quarter of the blocks for Ceres' Schur elimination to visit. The 48-DOF
// frame blocks have no template specialisation, and the dynamic-size
// eliminator, mostly per-block work, was half of the whole fit's time (bench
// at 10 frames/s: whole fit 9.3 -> 7.8 s, calibration 8.2 -> 6.7 s, MPJPE
// 1.04 mm either way).
template <int N>
class SubjectTagCost : public ceres::SizedCostFunction<2 * N, POISE_DOF_COUNT, kNB, 6> {
  public:
    SubjectTagCost(CalibrationFrame *frame, const poise_camera *cam, const poise_ceres_corner *c,
                   poise_quat qt)
        : frame_(frame), cam_(cam), qt_(qt) {
        std::copy(c, c + N, c_);
    }
    bool Evaluate(double const *const *p, double *r, double **J) const override {
        frame_->get(p[0], p[1]);
        const poise_xform &X = frame_->fk.joint[c_[0].joint];
        const double *tp = p[2];
        poise_quat qtag = poise_quat_mul(poise_ceres::rotvec_quat(tp), qt_);
        double Jl[9];
        if (J && J[2]) left_jacobian(tp, Jl);
        for (int k = 0; k < N; k++) {
            poise_vec3 v =
                poise_quat_rotate(qtag, c_[k].local); // corner offset from the tag origin
            poise_vec3 w = poise_xform_apply(X, poise_v3_add(v, poise_vec3{tp[3], tp[4], tp[5]}));
            double px[2], Jp[6];
            if (poise_camera_project(cam_, w, px, J ? Jp : nullptr)) return false;
            r[2 * k] = px[0] - c_[k].px[0];
            r[2 * k + 1] = px[1] - c_[k].px[1];
            if (!J) continue;
            calibration_jacobians(*frame_, c_[k].joint, w, Jp,
                                  J[0] ? J[0] + 2 * k * POISE_DOF_COUNT : nullptr,
                                  J[1] ? J[1] + 2 * k * kNB : nullptr);
            if (J[2]) {
                // d local / d w = -[v]x Jl(w) (left perturbation); d local / d t = I;
                // world: rotated by the joint's rotation.
                const double S[9] = {0, v.z, -v.y, -v.z, 0, v.x, v.y, -v.x, 0}; // -[v]x
                double L[3][6];
                for (int a = 0; a < 3; a++)
                    for (int c = 0; c < 3; c++) {
                        double s = 0;
                        for (int m = 0; m < 3; m++)
                            s += S[3 * a + m] * Jl[3 * m + c];
                        L[a][c] = s;
                        L[a][3 + c] = a == c ? 1.0 : 0.0;
                    }
                double Jt[3 * 6];
                for (int c = 0; c < 6; c++) {
                    poise_vec3 g = poise_quat_rotate(X.rot, poise_vec3{L[0][c], L[1][c], L[2][c]});
                    Jt[c] = g.x, Jt[6 + c] = g.y, Jt[12 + c] = g.z;
                }
                chain_projection(Jp, Jt, 6, J[2] + 2 * k * 6);
            }
        }
        return true;
    }

  private:
    CalibrationFrame *frame_;
    const poise_camera *cam_;
    poise_ceres_corner c_[N];
    poise_quat qt_;
};

// 4 when corners[i..i+3] are one detection (same frame, tag, camera and joint),
// else 1.
int detection_run(const poise_ceres_corner *corners, const int *frame_of, const int *tag_of, int i,
                  int n) {
    if (i + 4 > n) return 1;
    for (int q = i + 1; q < i + 4; q++)
        if (frame_of[q] != frame_of[i] || tag_of[q] != tag_of[i] ||
            corners[q].camera != corners[i].camera || corners[q].joint != corners[i].joint)
            return 1;
    return 4;
}

// prior_px * ((t - t_nominal) / sigma_pos, log(q qnominal^-1) / sigma_rot), with
// the rotation offset linearised about the start (w is small: a few degrees).
class PlacementNominalPrior : public ceres::SizedCostFunction<6, 6> {
  public:
    PlacementNominalPrior(const double *w0, poise_vec3 t0, double wp, double wr)
        : t0_(t0), wp_(wp), wr_(wr) {
        std::memcpy(w0_, w0, sizeof w0_);
    }
    bool Evaluate(double const *const *p, double *r, double **J) const override {
        for (int i = 0; i < 3; i++)
            r[i] = wr_ * (p[0][i] - w0_[i]);
        r[3] = wp_ * (p[0][3] - t0_.x), r[4] = wp_ * (p[0][4] - t0_.y),
        r[5] = wp_ * (p[0][5] - t0_.z);
        if (J && J[0])
            for (int i = 0; i < 36; i++)
                J[0][i] = i % 7 == 0 ? (i < 21 ? wr_ : wp_) : 0.0;
        return true;
    }
    // Multiplies both weights (the continuation in poise_ceres_calibrate_subject).
    void scale(double k) { wp_ *= k, wr_ *= k; }

  private:
    double w0_[3];
    poise_vec3 t0_;
    double wp_, wr_;
};

// A static frame of the neutral stance (the performer stands still in the
// canonical neutral pose: back and neck straight, shoulders relaxed, head level
// and facing forward, hands in line with the forearms, feet flat on the floor).
// It fixes what no amount of motion can: the orientation of an end segment
// (hand, head, foot) against its tags, a gauge along the innermost rotation
// axis of its joint (any constant offset there is absorbed by the tags'
// placements), which otherwise only the nominal layout holds (a hand tag 1.5 cm
// off on the wrist's curve turns 36 degrees). A middle segment of the spine has
// the same split in a weaker form: a constant turn of the abdomen against its
// tag, taken back at the chest, moves only the chest joint a little (studio4:
// abdomen and chest 2.6 and 3.4 degrees off all clip long, the abdomen tag 4.4 mm
// off; with the spine, neck and collars held here, 0.3 degrees and 2.9 mm).
// The residuals: the angles of the joints in kNeutralJoints, and each foot's up
// axis against world up (x, z), weight px per radian. Numeric derivatives: a
// few frames only.
constexpr int kNeutralJoints[] = {POISE_WRIST_L, POISE_WRIST_R, POISE_HEAD,     POISE_ABDOMEN,
                                  POISE_CHEST,   POISE_NECK,    POISE_COLLAR_L, POISE_COLLAR_R};
constexpr int kNeutralAngles = 3 * sizeof kNeutralJoints / sizeof kNeutralJoints[0];
struct NeutralPose {
    NeutralPose(const poise_body *body, poise_quat q0, double w) : body_(body), q0_(q0), w_(w) {}
    bool operator()(const double *p, double *r) const {
        // One residual per joint axis; an axis the joint does not turn about is 0.
        for (int i = 0; i < kNeutralAngles; i++) {
            int d = poise_joint_dof(kNeutralJoints[i / 3], i % 3);
            r[i] = d >= 0 ? w_ * p[d] : 0.0;
        }
        poise_pose pose;
        params_to_pose(p, q0_, &pose);
        poise_fk fk;
        poise_fk_compute(body_, &pose, &fk);
        const int feet[2] = {POISE_ANKLE_L, POISE_ANKLE_R};
        for (int k = 0; k < 2; k++) {
            poise_vec3 up = poise_quat_rotate(fk.joint[feet[k]].rot, poise_vec3{0, 1, 0});
            r[kNeutralAngles + 2 * k] = w_ * up.x, r[kNeutralAngles + 1 + 2 * k] = w_ * up.z;
        }
        return true;
    }
    const poise_body *body_;
    poise_quat q0_;
    double w_;
};
constexpr int kNeutralResiduals = kNeutralAngles + 4;
constexpr double kNeutralWeightPx = 100.0; // 1.7 px per degree

} // namespace

extern "C" int poise_ceres_calibrate_subject(
    poise_body *body, const poise_camera *cameras, const poise_ceres_corner *corners,
    const int *frame_of, const int *tag_of, int n, int k, poise_xform *placements,
    const poise_xform *nominal, int ntags, double sigma_pos_m, double sigma_rot_rad,
    double prior_px, double huber_px, const unsigned char *neutral, const poise_ceres_options *opt,
    poise_pose *poses, poise_ceres_summary *summary, poise_error *err) {
    poise_ceres::quiet();
    auto t0 = std::chrono::steady_clock::now();
    if (n < 1 || k < 1 || ntags < 1) return poise_error_set(err, "subject calibration: no corners");
    if (!(sigma_pos_m > 0) || !(sigma_rot_rad > 0))
        return poise_error_set(err, "subject calibration: prior sigmas must be positive");
    poise_ceres_options o = poise_ceres::options_or_default(opt);
    const PosesAndLengths start(body, poses, k);
    // Placements: rotation vector relative to the start rotation, translation.
    std::vector<double> tp(static_cast<size_t>(ntags) * 6);
    std::vector<poise_quat> qt(ntags);
    for (int t = 0; t < ntags; t++) {
        qt[t] = poise_quat_normalize(placements[t].rot);
        double *q = &tp[static_cast<size_t>(t) * 6];
        q[0] = q[1] = q[2] = 0;
        q[3] = placements[t].pos.x, q[4] = placements[t].pos.y, q[5] = placements[t].pos.z;
    }
    for (int i = 0; i < n; i++)
        if (frame_of[i] < 0 || frame_of[i] >= k || tag_of[i] < 0 || tag_of[i] >= ntags)
            return poise_error_set(err, "subject calibration: bad frame or tag index");
    ceres::HuberLoss loss(huber_px);
    const poise_body base = *body;
    // One start: its own copy of the parameters, frame caches and problem, so
    // two starts can be solved at once on two threads.
    struct Start {
        PosesAndLengths v;
        std::vector<double> tp;
        std::vector<CalibrationFrame> frames;
        std::unique_ptr<ceres::Problem> problem;
        std::vector<PlacementNominalPrior *> priors;
        ceres::Solver::Summary s;
        void scale_priors(double by) {
            for (auto *p : priors)
                p->scale(by);
        }
    };
    auto build = [&](Start &S) {
        S.v = start, S.tp = tp;
        S.frames = std::vector<CalibrationFrame>(k);
        for (int f = 0; f < k; f++)
            S.frames[f].base = &base, S.frames[f].q0 = start.q0[f];
        ceres::Problem::Options po;
        po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
        S.problem.reset(new ceres::Problem(po));
        ceres::Problem &problem = *S.problem;
        for (int i = 0, run; i < n; i += run) {
            int f = frame_of[i], t = tag_of[i];
            run = detection_run(corners, frame_of, tag_of, i, n);
            CalibrationFrame *frame = &S.frames[f];
            const poise_camera *cam = &cameras[corners[i].camera];
            ceres::CostFunction *cost =
                run == 4 ? static_cast<ceres::CostFunction *>(
                               new SubjectTagCost<4>(frame, cam, &corners[i], qt[t]))
                         : new SubjectTagCost<1>(frame, cam, &corners[i], qt[t]);
            problem.AddResidualBlock(cost, huber_px > 0 ? &loss : nullptr, S.v.frame(f), S.v.len,
                                     &S.tp[static_cast<size_t>(t) * 6]);
        }
        // The calibration frames' poses are not bounded by the joint limits
        // (the tracking passes that make the clip are): Ceres projects a step
        // onto the bounds, and with a frame's arm against a limit the
        // projected steps kept failing until the step tolerance stopped the
        // solve (studio4 at 10 frames/s, 30 % of the detections dropped:
        // stopped at cost 5,595, 360 without bounds; MPJPE 6.5 -> 4.4 mm; no
        // change with all detections).
        for (int f = 0; f < k; f++) {
            double *xf = S.v.frame(f);
            if (!problem.HasParameterBlock(xf)) continue;
            if (o.hold_neck_twist) problem.AddResidualBlock(new RestPrior, nullptr, xf);
            if (neutral && neutral[f])
                problem.AddResidualBlock(
                    new ceres::NumericDiffCostFunction<NeutralPose, ceres::CENTRAL,
                                                       kNeutralResiduals, POISE_DOF_COUNT>(
                        new NeutralPose(&base, start.q0[f], kNeutralWeightPx)),
                    nullptr, xf);
        }
        for (int t = 0; t < ntags; t++) {
            double *q = &S.tp[static_cast<size_t>(t) * 6];
            if (!problem.HasParameterBlock(q)) continue;
            // exp(w) qt = nominal at w = log(nominal qt^-1) (to first order in
            // the offset: the prior's rotation residual is w minus that).
            poise_vec3 wl = quat_log(poise_quat_mul(nominal[t].rot, poise_quat_conj(qt[t])));
            double wn[3] = {wl.x, wl.y, wl.z};
            S.priors.push_back(new PlacementNominalPrior(wn, nominal[t].pos, prior_px / sigma_pos_m,
                                                         prior_px / sigma_rot_rad));
            problem.AddResidualBlock(S.priors.back(), nullptr, q);
        }
        // Lengths held to their start by 100 px per metre (0.5 px per 5 mm): a
        // length and the placements of its child segment's tags along the
        // bone are nearly a gauge, which joint motion alone resolves. 1000
        // px/m (the old weight, 30x the placements' prior) pinned every length
        // at the start body; studio4 MPJPE 9.9 -> 8.9 mm over the whole motion
        // (3 frames/s), 14.0 -> 13.7 mm on its first 24 frames; 33 px/m let one
        // frame diverge.
        add_length_prior(&problem, S.v.len, 100.0);
    };
    // Schur complement: the frames' poses (no residual joins two frames) are
    // eliminated frame by frame, leaving a dense system of the 16 lengths and
    // 6 per tag (172 unknowns on studio4). SPARSE_NORMAL_CHOLESKY on the whole
    // problem spent ~45 % of the calibration forming and factoring J'J. One
    // thread per solve: Ceres' threaded sums change order from run to run, and
    // the 30-50 steps of a solve on dropped detections amplified that to
    // 0.1 mm of MPJPE between two runs (1.35 vs 1.49 mm on studio4); the
    // second start runs beside the first instead.
    auto solve = [&](Start &S) {
        ceres::Solver::Options so;
        poise_ceres::base_options(o, &so);
        so.linear_solver_type = ceres::DENSE_SCHUR;
        so.num_threads = 1;
        auto *ordering = new ceres::ParameterBlockOrdering;
        for (int f = 0; f < k; f++) {
            double *xf = S.v.frame(f);
            if (S.problem->HasParameterBlock(xf)) ordering->AddElementToGroup(xf, 0);
        }
        ordering->AddElementToGroup(S.v.len, 1);
        for (int t = 0; t < ntags; t++) {
            double *q = &S.tp[static_cast<size_t>(t) * 6];
            if (S.problem->HasParameterBlock(q)) ordering->AddElementToGroup(q, 1);
        }
        so.linear_solver_ordering.reset(ordering);
        ceres::Solve(so, S.problem.get(), &S.s);
    };
    // Two starts of the same problem, the lower final cost kept. The plain solve
    // from the layout, and a continuation: a first solve with the placements
    // held 10x nearer the layout, so the poses and lengths settle before the
    // placements move freely. Either can stop in a wrong basin. studio4 at 30
    // frames/s with 30 % of the detections dropped: plainly the left arm's tags
    // all slid 12-16 mm and its clavicle took +6.9 % (cost 304; from the true
    // placements 280), MPJPE 3.54 mm; continued 1.20 mm. hard's first 60
    // frames: continued 81.5 mm, plainly 64.1 mm. 100x was worse (3.8 mm).
    Start plain, cont;
    build(plain);
    auto continuation = [&] {
        cont.scale_priors(10.0);
        solve(cont);
        cont.scale_priors(0.1);
        if (cont.s.IsSolutionUsable()) solve(cont);
    };
    if (o.second_start) {
        build(cont);
        bool together = poise_ceres::threads(o) >= 2;
        std::thread beside;
        if (together) {
            try {
                beside = std::thread(continuation);
            } catch (const std::system_error &) {
                together = false; // no thread to be had: one after the other
            }
        }
        solve(plain);
        if (together)
            beside.join();
        else
            continuation();
    } else {
        solve(plain);
    }
    if (!plain.s.IsSolutionUsable())
        return poise_error_set(err, "subject calibration: Ceres failed: %s",
                               plain.s.message.c_str());
    Start &best =
        o.second_start && cont.s.IsSolutionUsable() && cont.s.final_cost < plain.s.final_cost
            ? cont
            : plain;
    best.v.store(body, poses);
    for (int t = 0; t < ntags; t++) {
        const double *q = &best.tp[static_cast<size_t>(t) * 6];
        placements[t].rot =
            poise_quat_normalize(poise_quat_mul(poise_ceres::rotvec_quat(q), qt[t]));
        placements[t].pos = poise_vec3{q[3], q[4], q[5]};
    }
    poise_ceres::fill_summary(best.s, poise_ceres::seconds_since(t0), summary);
    return 0;
}
