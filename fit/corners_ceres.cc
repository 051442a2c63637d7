// Tag-corner fits (fit/poise/fit_ceres.h): per-frame pose from the corners seen
// in every camera, and tag placements given poses (the subject calibrations
// are in calibrate_ceres.cc). The projection is the C camera
// model (capture/poise/camera.h, distortion included) with its analytic 2 x 3
// Jacobian, chained with poise_fk_jacobian: one code path for 1..N cameras.
#include <cstring>
#include <vector>

#include "ceres_internal.hh"
#include "poise/camera.h"

namespace {

using poise_ceres::chain_projection;
using poise_ceres::CornerCost;
using poise_ceres::FkCache;
using poise_ceres::left_jacobian;
using poise_ceres::params_to_pose;
using poise_ceres::quat_log;
using poise_ceres::RestPrior;
using poise_ceres::root_columns_to_r;

// smooth * (x - pred) on all 48 parameters (pred in the same parametrisation).
class SecondDifference : public ceres::SizedCostFunction<POISE_DOF_COUNT, POISE_DOF_COUNT> {
  public:
    SecondDifference(const double *pred, double w) : w_(w) {
        std::memcpy(pred_, pred, sizeof pred_);
    }
    bool Evaluate(double const *const *p, double *r, double **J) const override {
        for (int i = 0; i < POISE_DOF_COUNT; i++)
            r[i] = w_ * (p[0][i] - pred_[i]);
        if (J && J[0]) {
            std::memset(J[0], 0, sizeof(double) * POISE_DOF_COUNT * POISE_DOF_COUNT);
            for (int i = 0; i < POISE_DOF_COUNT; i++)
                J[0][i * POISE_DOF_COUNT + i] = w_;
        }
        return true;
    }

  private:
    double pred_[POISE_DOF_COUNT];
    double w_;
};

// Placement residual: one corner of the tag under the 6-DOF placement (rotation
// vector on the left of the nominal rotation, translation).
struct PlacementCorner {
    PlacementCorner(const poise_camera *cam, poise_xform joint, poise_vec3 c, const double *px,
                    poise_quat q0)
        : cam_(cam), joint_(joint), c_(c), q0_(q0) {
        px_[0] = px[0], px_[1] = px[1];
    }
    bool operator()(const double *p, double *r) const {
        poise_quat q = poise_quat_mul(poise_ceres::rotvec_quat(p), q0_);
        poise_vec3 local = poise_v3_add(poise_quat_rotate(q, c_), poise_vec3{p[3], p[4], p[5]});
        poise_vec3 w = poise_xform_apply(joint_, local);
        double px[2];
        if (poise_camera_project(cam_, w, px, nullptr)) return false;
        r[0] = px[0] - px_[0];
        r[1] = px[1] - px_[1];
        return true;
    }
    const poise_camera *cam_;
    poise_xform joint_;
    poise_vec3 c_;
    double px_[2];
    poise_quat q0_;
};

} // namespace

extern "C" int poise_ceres_fit_corners(const poise_body *body, const poise_camera *cameras,
                                       const poise_ceres_corner *corners, int n, double huber_px,
                                       const poise_pose *prev1, const poise_pose *prev2,
                                       double smooth, const poise_ceres_options *opt,
                                       poise_pose *pose, signed char *held,
                                       poise_ceres_summary *summary, poise_error *err) {
    poise_ceres::quiet();
    auto t0 = std::chrono::steady_clock::now();
    if (n < 1) return poise_error_set(err, "corner fit: no corners");
    poise_ceres_options o = poise_ceres::options_or_default(opt);
    double x[POISE_DOF_COUNT];
    FkCache cache;
    cache.body = body;
    poise_ceres::pose_to_params(*pose, x, &cache.q0);
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    ceres::HuberLoss loss(huber_px);
    for (int i = 0; i < n; i++) {
        if (!std::isfinite(corners[i].px[0]) || !std::isfinite(corners[i].px[1]))
            return poise_error_set(err, "corner fit: corner %d is not finite", i);
        problem.AddResidualBlock(new CornerCost(&cache, &cameras[corners[i].camera], corners[i]),
                                 huber_px > 0 ? &loss : nullptr, x);
    }
    if (prev1 && prev2 && smooth > 0) {
        // Prediction 2 x1 - x2 in the parametrisation centred on the start's
        // orientation q0: root rotation by the relative rotation of the last step.
        double pred[POISE_DOF_COUNT];
        poise_vec3 t = poise_v3_sub(poise_v3_scale(prev1->root_pos, 2), prev2->root_pos);
        pred[0] = t.x, pred[1] = t.y, pred[2] = t.z;
        poise_quat step = poise_quat_mul(prev1->root_rot, poise_quat_conj(prev2->root_rot));
        poise_quat qp = poise_quat_mul(step, prev1->root_rot);
        poise_vec3 r = quat_log(poise_quat_mul(qp, poise_quat_conj(cache.q0)));
        pred[3] = r.x, pred[4] = r.y, pred[5] = r.z;
        for (int i = 0; i < POISE_ANGLE_COUNT; i++)
            pred[6 + i] = 2 * prev1->angle[i] - prev2->angle[i];
        problem.AddResidualBlock(new SecondDifference(pred, smooth), nullptr, x);
    }
    if (o.hold_neck_twist) problem.AddResidualBlock(new RestPrior, nullptr, x);
    if (o.damping > 0) {
        // Corners in pixels: the damping weight is per metre of marker residual;
        // scale it to pixels at ~1000 px per metre.
        std::vector<double> start(x, x + POISE_DOF_COUNT);
        struct Damp : public ceres::SizedCostFunction<POISE_ANGLE_COUNT, POISE_DOF_COUNT> {
            double s[POISE_ANGLE_COUNT], w;
            bool Evaluate(double const *const *p, double *r, double **J) const override {
                for (int i = 0; i < POISE_ANGLE_COUNT; i++)
                    r[i] = w * (p[0][6 + i] - s[i]);
                if (J && J[0]) {
                    std::memset(J[0], 0, sizeof(double) * POISE_ANGLE_COUNT * POISE_DOF_COUNT);
                    for (int i = 0; i < POISE_ANGLE_COUNT; i++)
                        J[0][i * POISE_DOF_COUNT + 6 + i] = w;
                }
                return true;
            }
        };
        auto *d = new Damp;
        std::memcpy(d->s, x + 6, sizeof d->s);
        d->w = o.damping * 1000.0;
        problem.AddResidualBlock(d, nullptr, x);
    }
    ceres::Solver::Options so;
    poise_ceres::base_options(o, &so);
    so.num_threads = 1; // FkCache: one evaluation at a time
    so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    ceres::Solver::Summary s;
    int iterations = 0;
    signed char held_local[POISE_DOF_COUNT] = {0};
    poise_ceres_solve_pose_with_limits(so, &problem, x, held ? held : held_local, &s, &iterations);
    if (!s.IsSolutionUsable())
        return poise_error_set(err, "corner fit: Ceres failed: %s", s.message.c_str());
    params_to_pose(x, cache.q0, pose);
    poise_ceres::fill_summary(s, poise_ceres::seconds_since(t0), summary);
    if (summary) summary->iterations = iterations;
    return 0;
}

extern "C" int poise_ceres_fit_placement(const poise_camera *cameras, const int *camera,
                                         const poise_xform *joint_world,
                                         const poise_vec3 *tag_corner, const double (*px)[2], int n,
                                         double huber_px, poise_xform *P, poise_error *err) {
    poise_ceres::quiet();
    if (n < 4) return poise_error_set(err, "placement fit: needs at least one tag detection");
    double p[6] = {0, 0, 0, P->pos.x, P->pos.y, P->pos.z};
    poise_quat q0 = P->rot;
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    ceres::HuberLoss loss(huber_px);
    for (int i = 0; i < n; i++)
        problem.AddResidualBlock(
            new ceres::NumericDiffCostFunction<PlacementCorner, ceres::CENTRAL, 2, 6>(
                new PlacementCorner(&cameras[camera[i]], joint_world[i], tag_corner[i], px[i], q0)),
            huber_px > 0 ? &loss : nullptr, p);
    // Prior towards the nominal placement (where the tag was meant to go): the
    // corners alone trade a tag's placement against its joint's centre; 300 px
    // per metre and per radian keeps the usual 1-2 cm of misplacement cheap
    // while holding directions the data do not see.
    struct PlacementPrior : public ceres::SizedCostFunction<6, 6> {
        double t0[3];
        bool Evaluate(double const *const *p, double *r, double **J) const override {
            for (int i = 0; i < 6; i++)
                r[i] = 300.0 * (p[0][i] - (i < 3 ? 0.0 : t0[i - 3]));
            if (J && J[0])
                for (int i = 0; i < 36; i++)
                    J[0][i] = i % 7 == 0 ? 300.0 : 0.0;
            return true;
        }
    };
    auto *prior = new PlacementPrior;
    prior->t0[0] = p[3], prior->t0[1] = p[4], prior->t0[2] = p[5];
    problem.AddResidualBlock(prior, nullptr, p);
    ceres::Solver::Options so;
    poise_ceres_options o;
    poise_ceres_options_default(&o);
    o.max_iterations = 30;
    o.cold_start = 1;
    poise_ceres::base_options(o, &so);
    so.linear_solver_type = ceres::DENSE_QR;
    ceres::Solver::Summary s;
    ceres::Solve(so, &problem, &s);
    if (!s.IsSolutionUsable())
        return poise_error_set(err, "placement fit: Ceres failed: %s", s.message.c_str());
    P->rot = poise_quat_normalize(poise_quat_mul(poise_ceres::rotvec_quat(p), q0));
    P->pos = poise_vec3{p[3], p[4], p[5]};
    return 0;
}
