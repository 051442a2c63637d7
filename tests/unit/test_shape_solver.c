/* The body shape solver over every built-in shape set: feet fixed, COM on its
 * target, spine DOFs = class weight x amplitude, reach within 1 mm or flagged,
 * the paper's behaviours (posture, recoil/interest, beauty line, Fig. 1 reach),
 * and clear errors for bad parameters. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "poise/shape_set.h"
#include "poise/shape_solver.h"

static poise_body body;

/* Objects at 8 positions around the body: 1 m from the feet midpoint, 1.2 m up. */
static poise_vec3 object_at(int k) {
    double a = k * POISE_PI / 4;
    return poise_v3(sin(a), 1.2, cos(a));
}

static int solve_set(const poise_shape_set *set, double i, const poise_vec3 *obj,
                     const poise_reach *reach_r, poise_shape_params *q, poise_shape_state *st,
                     poise_shape_result *r, poise_error *err) {
    poise_shape_params base;
    poise_shape_params_default(&body, &base);
    if (reach_r) base.reach[POISE_RIGHT] = *reach_r;
    poise_shape_vector v;
    if (poise_shape_set_eval(set, i, obj, base.feet, &v, err)) return -1;
    poise_shape_vector_apply(&v, &base, q);
    return poise_shape_solve(&body, q, st, r, err);
}

/* Largest |spine DOF - weight x amplitude| (neck/head only without gaze). */
static double spine_deviation(const poise_shape_params *q, const poise_shape_result *r) {
    static const int joints[4] = {POISE_ABDOMEN, POISE_CHEST, POISE_NECK, POISE_HEAD};
    double dev = 0;
    int n = q->gaze_active ? 2 : 4;
    for (int j = 0; j < n; j++) {
        double ex = r->amp[POISE_AMP_SAGITTAL] *
                        poise_spine_weight(POISE_PLANE_SAGITTAL, q->torso.sagittal_class, j) +
                    (j == 0 ? r->amp[POISE_AMP_ABDOMEN_X] : 0);
        double ey = r->amp[POISE_AMP_TRANSVERSE] / 4;
        double ez = r->amp[POISE_AMP_CORONAL] *
                    poise_spine_weight(POISE_PLANE_CORONAL, q->torso.coronal_class, j);
        const double *a = r->pose.angle;
        dev = fmax(dev, fabs(a[poise_joint_dof(joints[j], 0) - 6] - ex));
        dev = fmax(dev, fabs(a[poise_joint_dof(joints[j], 1) - 6] - ey));
        dev = fmax(dev, fabs(a[poise_joint_dof(joints[j], 2) - 6] - ez));
    }
    return dev;
}

static void sweep_all_sets(void) {
    poise_error err;
    int solves = 0, com_checked = 0, reached = 0, flagged = 0, failures = 0;
    double max_drift = 0, max_com = 0, max_spine = 0, max_reach_err = 0, max_flag_dev = 0;
    for (int s = 0; s < poise_shape_set_builtin_count(); s++) {
        poise_shape_set set;
        CHECK(poise_shape_set_builtin(poise_shape_set_builtin_name(s), &set, &err) == 0, "%s",
              err.message);
        for (int k = 0; k < 8; k++) {
            poise_vec3 obj = object_at(k);
            poise_shape_state st;
            poise_shape_state_reset(&st);
            for (double i = -1; i <= 1.5 + 1e-9; i += 0.25) {
                /* three runs: no reach, a reachable right-wrist target, an
                 * unreachable one (2.5 m ahead) */
                for (int run = 0; run < 3; run++) {
                    poise_reach rr = {0, {0, 0, 0}};
                    if (run == 1) rr.active = 1, rr.target = poise_v3(-0.3, 1.05, 0.45);
                    if (run == 2) rr.active = 1, rr.target = poise_v3(-0.3, 1.2, 2.5);
                    poise_shape_params q;
                    poise_shape_result r;
                    int rc =
                        solve_set(&set, i, &obj, run ? &rr : NULL, &q, run ? NULL : &st, &r, &err);
                    solves++;
                    if (rc) {
                        failures++;
                        CHECK(0, "%s i=%.2f object %d run %d: %s", set.name, i, k, run,
                              err.message);
                        continue;
                    }
                    max_drift = fmax(max_drift, r.feet_drift_m);
                    CHECK(r.feet_drift_m <= 1e-6, "%s i=%.2f obj %d: feet moved %.3g m", set.name,
                          i, k, r.feet_drift_m);
                    if (r.target_inside_support) {
                        com_checked++;
                        max_com = fmax(max_com, r.com_error_m);
                        CHECK(r.com_error_m <= 1e-3, "%s i=%.2f obj %d: COM %.3g m off target",
                              set.name, i, k, r.com_error_m);
                    }
                    double sd = spine_deviation(&q, &r);
                    max_spine = fmax(max_spine, sd);
                    CHECK(sd < 1e-12, "%s i=%.2f obj %d: spine DOF off weight x amplitude by %g",
                          set.name, i, k, sd);
                    if (run == 1) {
                        CHECK(r.reach[POISE_RIGHT].reachable,
                              "%s i=%.2f obj %d: reachable target missed by %.3g m", set.name, i, k,
                              r.reach[POISE_RIGHT].error_m);
                        if (r.reach[POISE_RIGHT].reachable) reached++;
                        max_reach_err = fmax(max_reach_err, r.reach[POISE_RIGHT].error_m);
                        CHECK(r.reach[POISE_RIGHT].error_m <= 1e-3, "%s i=%.2f: reach error %.3g m",
                              set.name, i, r.reach[POISE_RIGHT].error_m);
                    }
                    if (run == 2) {
                        CHECK(!r.reach[POISE_RIGHT].reachable,
                              "%s: 2.5 m target flagged unreachable", set.name);
                        flagged += !r.reach[POISE_RIGHT].reachable;
                        /* closest reach: the arm straight toward the target */
                        double closest = r.reach[POISE_RIGHT].shoulder_target_m -
                                         r.reach[POISE_RIGHT].max_reach_m;
                        double dev = fabs(r.reach[POISE_RIGHT].error_m - closest);
                        max_flag_dev = fmax(max_flag_dev, dev);
                        CHECK(dev < 1e-6 && closest > 0,
                              "%s: flagged distance %.6f vs closest %.6f", set.name,
                              r.reach[POISE_RIGHT].error_m, closest);
                    }
                }
            }
        }
    }
    check_note(
        "%d solves (6 sets x 11 intensities x 8 objects x {free, reachable, unreachable}), %d "
        "failed",
        solves, failures);
    check_note("feet drift max %.2e m; COM error max %.2e m over %d in-support targets", max_drift,
               max_com, com_checked);
    check_note("spine DOF vs weight x amplitude max %.2e; reachable targets reached %d, max error "
               "%.2e m; unreachable flagged %d (closest-distance mismatch max %.2e m)",
               max_spine, reached, max_reach_err, flagged, max_flag_dev);
}

/* World pitch (forward tilt) of a joint frame's +Y axis, rad. */
static double pitch(const poise_fk *fk, int joint) {
    poise_vec3 y = poise_quat_rotate(fk->joint[joint].rot, poise_v3(0, 1, 0));
    return atan2(y.z, y.y);
}

static void posture_behaviour(void) {
    poise_error err;
    poise_shape_set set;
    poise_shape_set_builtin("posture", &set, &err);
    double chest[3], head[3], headz[3];
    for (int k = 0; k < 3; k++) {
        double i = k - 1.0; /* -1, 0, 1 */
        poise_shape_params q;
        poise_shape_result r;
        CHECK(solve_set(&set, i, NULL, NULL, &q, NULL, &r, &err) == 0, "%s", err.message);
        poise_fk fk;
        poise_fk_compute(&body, &r.pose, &fk);
        chest[k] = pitch(&fk, POISE_CHEST);
        head[k] = pitch(&fk, POISE_HEAD);
        headz[k] = fk.joint[POISE_HEAD].pos.z - fk.joint[POISE_PELVIS].pos.z;
    }
    check_note("posture chest pitch (deg) -1/0/+1: %.1f %.1f %.1f; head pitch %.1f %.1f %.1f; head "
               "ahead of pelvis (m) %.3f %.3f %.3f",
               chest[0] / POISE_DEG, chest[1] / POISE_DEG, chest[2] / POISE_DEG,
               head[0] / POISE_DEG, head[1] / POISE_DEG, head[2] / POISE_DEG, headz[0], headz[1],
               headz[2]);
    CHECK(chest[0] > chest[1] + 5 * POISE_DEG, "hunched: chest pitches forward");
    CHECK(head[0] > head[1] + 10 * POISE_DEG, "hunched: head forward");
    CHECK(headz[0] > headz[1] + 0.05, "hunched: head ahead of the pelvis");
    CHECK(chest[2] < chest[1] - 2 * POISE_DEG, "over-erect: chest extends");
    CHECK(head[2] < head[1] - 2 * POISE_DEG, "over-erect: head back");
    /* knees only near the hunched end */
    poise_shape_vector v;
    poise_shape_params base;
    poise_shape_params_default(&body, &base);
    poise_shape_set_eval(&set, -0.5, NULL, base.feet, &v, &err);
    CHECK(v.v[POISE_SP_KNEE_L] == 0 && v.v[POISE_SP_KNEE_R] == 0, "knees straight at -0.5");
    poise_shape_set_eval(&set, -1.0, NULL, base.feet, &v, &err);
    CHECK(v.v[POISE_SP_KNEE_L] > 0.2, "knees bent at -1 (%g)", v.v[POISE_SP_KNEE_L]);
    CHECK(v.states[POISE_ST_SAGITTAL_CLASS] == POISE_SPINE_LARGE_C, "Large C below zero");
    poise_shape_set_eval(&set, 0.5, NULL, base.feet, &v, &err);
    CHECK(v.states[POISE_ST_SAGITTAL_CLASS] == POISE_SPINE_SMALL_S, "Small S above zero");
}

static double hdist(poise_vec3 a, poise_vec3 b) {
    return hypot(a.x - b.x, a.z - b.z);
}

static void recoil_interest(void) {
    poise_error err;
    const char *names[4] = {"recoil", "strong-recoil", "interest", "interest-c"};
    for (int n = 0; n < 4; n++) {
        poise_shape_set set;
        poise_shape_set_builtin(names[n], &set, &err);
        int away = n < 2;
        double worst_com = INFINITY, worst_chest = INFINITY;
        for (int k = 0; k < 8; k++) {
            poise_vec3 obj = object_at(k);
            poise_shape_params q0, q1;
            poise_shape_result r0, r1;
            CHECK(solve_set(&set, 0, &obj, NULL, &q0, NULL, &r0, &err) == 0, "%s", err.message);
            CHECK(solve_set(&set, 1, &obj, NULL, &q1, NULL, &r1, &err) == 0, "%s", err.message);
            poise_fk f0, f1;
            poise_fk_compute(&body, &r0.pose, &f0);
            poise_fk_compute(&body, &r1.pose, &f1);
            double dcom = hdist(r1.com, obj) - hdist(r0.com, obj);
            double dchest =
                hdist(f1.joint[POISE_NECK].pos, obj) - hdist(f0.joint[POISE_NECK].pos, obj);
            if (!away) dcom = -dcom, dchest = -dchest;
            worst_com = fmin(worst_com, dcom);
            worst_chest = fmin(worst_chest, dchest);
            if (n == 0 || n == 2) {
                CHECK(dcom > 0.01, "%s object %d: COM %s by %.3f m", names[n], k,
                      away ? "away" : "toward", dcom);
                CHECK(dchest > 0.02, "%s object %d: chest %s by %.3f m", names[n], k,
                      away ? "away" : "toward", dchest);
            }
        }
        check_note(
            "%s at 1 over 8 object positions: COM moves %s by >= %.3f m, upper chest by >= %.3f m",
            names[n], away ? "away" : "toward", worst_com, worst_chest);
    }
}

/* Gaze at an object moving round behind the body (90..270 deg, 1 deg steps;
 * 180 deg is the point (0, 1.2, -1) that used to stall the balance search when
 * the look-at flipped from one shoulder to the other): every solve lands the COM
 * within balance_tol with a few evaluations, and the neck/head move
 * continuously from one step to the next. */
static void gaze_behind(void) {
    poise_error err;
    const char *names[3] = {"interest-c", "interest", "strong-recoil"};
    for (int n = 0; n < 3; n++) {
        poise_shape_set set;
        poise_shape_set_builtin(names[n], &set, &err);
        double prev[6] = {0}, worst_jump = 0, worst_com = 0;
        int max_evals = 0, failed = 0;
        for (int deg = 90; deg <= 270; deg++) {
            double a = deg * POISE_DEG;
            poise_vec3 obj = poise_v3(sin(a), 1.2, cos(a));
            poise_shape_params q;
            poise_shape_result r;
            if (solve_set(&set, 0.625, &obj, NULL, &q, NULL, &r, &err) || !r.balance_converged) {
                failed++;
                CHECK(0, "%s object at %d deg: %s (COM %.3g m off)", names[n], deg, err.message,
                      r.com_error_m);
                continue;
            }
            worst_com = fmax(worst_com, r.com_error_m);
            max_evals = r.balance_evals > max_evals ? r.balance_evals : max_evals;
            const double *cur = &r.pose.angle[POISE_DOF_NECK_X - 6];
            for (int k = 0; k < 6; k++) {
                if (deg > 90) worst_jump = fmax(worst_jump, fabs(cur[k] - prev[k]));
                prev[k] = cur[k];
            }
        }
        check_note("%s at 0.625, gaze object round the back in 1 deg steps: %d failed, COM error "
                   "max %.2e m, balance evaluations max %d, neck/head change per step max %.2f "
                   "deg",
                   names[n], failed, worst_com, max_evals, worst_jump / POISE_DEG);
        CHECK(max_evals <= 8, "%s: balance converges in a few evaluations (%d)", names[n],
              max_evals);
        CHECK(worst_jump <= 3 * POISE_DEG, "%s: neck/head continuous (%.2f deg per step)", names[n],
              worst_jump / POISE_DEG);
    }
}

static void beauty_line(void) {
    poise_error err;
    poise_shape_set set;
    poise_shape_set_builtin("beauty-line", &set, &err);
    poise_shape_params q;
    poise_shape_result rp, rn;
    solve_set(&set, 1, NULL, NULL, &q, NULL, &rp, &err);
    solve_set(&set, -1, NULL, NULL, &q, NULL, &rn, &err);
    double kl_p = rp.pose.angle[POISE_DOF_KNEE_L_X - 6],
           kr_p = rp.pose.angle[POISE_DOF_KNEE_R_X - 6];
    double kl_n = rn.pose.angle[POISE_DOF_KNEE_L_X - 6],
           kr_n = rn.pose.angle[POISE_DOF_KNEE_R_X - 6];
    check_note("beauty-line knees (deg): +1 left %.1f right %.1f; -1 left %.1f right %.1f",
               kl_p / POISE_DEG, kr_p / POISE_DEG, kl_n / POISE_DEG, kr_n / POISE_DEG);
    CHECK(kl_p > kr_p + 0.2, "+1 bends the left knee");
    CHECK(kr_n > kl_n + 0.2, "-1 bends the right knee");
}

static void figure1_reach(void) {
    poise_error err;
    poise_vec3 target = poise_v3(-0.3, 1.15, 0.55); /* right hand, in front */
    const char *sets[4] = {NULL, "beauty-line", "recoil", "interest"};
    for (int n = 0; n < 4; n++) {
        poise_shape_params q;
        poise_shape_result r;
        poise_reach rr = {1, target};
        if (!sets[n]) {
            poise_shape_params_default(&body, &q);
            q.reach[POISE_RIGHT] = rr;
            CHECK(poise_shape_solve(&body, &q, NULL, &r, &err) == 0, "%s", err.message);
        } else {
            poise_shape_set set;
            poise_shape_set_builtin(sets[n], &set, &err);
            CHECK(solve_set(&set, 1, &target, &rr, &q, NULL, &r, &err) == 0, "%s", err.message);
        }
        check_note("Fig. 1 reach, %s: wrist error %.2e m, iterations %d, objective %.4f, %.0f us",
                   sets[n] ? sets[n] : "default", r.reach[POISE_RIGHT].error_m, r.iterations,
                   r.objective, r.solve_us);
        CHECK(r.reach[POISE_RIGHT].reachable && r.reach[POISE_RIGHT].error_m <= 1e-3, "%s reaches",
              sets[n] ? sets[n] : "default");
    }
}

static void bad_parameters(void) {
    poise_error err;
    poise_shape_params q;
    poise_shape_result r;
    poise_shape_params_default(&body, &q);
    q.torso.sagittal = NAN;
    CHECK(poise_shape_solve(&body, &q, NULL, &r, &err) != 0, "NaN amplitude rejected");
    check_note("NaN: %s", err.message);
    poise_shape_params_default(&body, &q);
    CHECK(poise_shape_params_parse("{\"sagittal_class\": \"medium-s\"}", "p.json", &q, &err) != 0,
          "unknown class rejected");
    check_note("unknown class: %s", err.message);
    CHECK(strstr(err.message, "medium-s") != NULL, "message names the class");
    poise_shape_set set;
    CHECK(poise_shape_set_builtin("sulk", &set, &err) != 0, "unknown set rejected");
    check_note("unknown set: %s", err.message);
    poise_shape_set_builtin("posture", &set, &err);
    poise_shape_vector v;
    CHECK(poise_shape_set_eval(&set, 2.0, NULL, q.feet, &v, &err) != 0, "intensity outside range");
    check_note("out of range: %s", err.message);
    CHECK(poise_shape_set_eval(&set, NAN, NULL, q.feet, &v, &err) != 0, "NaN intensity");
    poise_fk fk;
    poise_pose rest;
    poise_pose_rest(&body, &rest);
    poise_fk_compute(&body, &rest, &fk);
    q.reach[POISE_LEFT].active = 1;
    q.reach[POISE_LEFT].target = fk.joint[POISE_CHEST].pos; /* inside the chest */
    CHECK(poise_shape_solve(&body, &q, NULL, &r, &err) != 0, "target inside the body rejected");
    check_note("inside: %s", err.message);
    CHECK(strstr(err.message, "inside the body") != NULL, "message says inside the body");
    poise_shape_params_default(&body, &q);
    q.head_weight = 1.5;
    CHECK(poise_shape_solve(&body, &q, NULL, &r, &err) != 0, "head weight > 1 rejected");
}

static void neutral_is_rest(void) {
    poise_error err;
    poise_shape_params q;
    poise_shape_result r;
    poise_shape_params_default(&body, &q);
    CHECK(poise_shape_solve(&body, &q, NULL, &r, &err) == 0, "%s", err.message);
    poise_pose rest;
    poise_pose_rest(&body, &rest);
    double dev = poise_v3_dist(r.pose.root_pos, rest.root_pos);
    for (int a = 0; a < POISE_ANGLE_COUNT; a++)
        dev = fmax(dev, fabs(r.pose.angle[a] - rest.angle[a]));
    check_note("zero shape vector: pose within %.2e of the rest pose; %d iterations", dev,
               r.iterations);
    CHECK(dev < 1e-9, "the zero vector is the neutral pose");
    CHECK(r.iterations == 0, "no optimisation needed without targets");
}

static void sequence_mode(void) {
    /* The sequence step (feedback controller, then landing) meets the target
     * every frame of a moving shape. */
    poise_error err;
    poise_shape_set set;
    poise_shape_set_builtin("recoil", &set, &err);
    poise_shape_state st;
    poise_shape_state_reset(&st);
    double worst = 0;
    int evals = 0;
    for (int f = 0; f <= 40; f++) {
        double i = 1.5 * sin(f * 0.08);
        poise_shape_params base, q;
        poise_shape_params_default(&body, &base);
        poise_shape_vector v;
        poise_vec3 obj = poise_v3(0.5, 1.2, 0.8);
        poise_shape_set_eval(&set, i, &obj, base.feet, &v, &err);
        poise_shape_vector_apply(&v, &base, &q);
        poise_shape_result r;
        CHECK(poise_shape_solve_step(&body, &q, &st, &r, &err) == 0, "%s", err.message);
        worst = fmax(worst, r.com_error_m);
        evals += r.balance_evals;
    }
    check_note("sequence of 41 frames: COM error max %.2e m, %.1f balance evaluations per frame",
               worst, evals / 41.0);
    CHECK(worst <= 1e-3, "sequence lands on the balance target");
}

int main(void) {
    poise_error err;
    poise_body_init(&body, 1.75, &err);
    neutral_is_rest();
    sweep_all_sets();
    posture_behaviour();
    recoil_interest();
    gaze_behind();
    beauty_line();
    figure1_reach();
    bad_parameters();
    sequence_mode();
    return check_done();
}
