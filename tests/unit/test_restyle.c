/* Restyle on real clips, fitted with the clip fit (fit/poise/fit.h): identity at
 * intensity 0 (canonical poses and the source rig), planted feet, COM path, pops,
 * reach over frames 40-80, posture against the actor's own tired/old walks, and
 * stance exaggeration. Prints every figure it checks. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "poise/arms.h"
#include "poise/bvh.h"
#include "poise/fit.h"
#include "poise/restyle.h"
#include "poise/rigmap.h"

#define BANDAI "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/"

typedef struct fitted {
    poise_clip clip;
    poise_rigmap map;
    poise_fit_clip_result fit;
    int ok;
} fitted;

static void fit_clip(const char *path, fitted *c, int last) {
    memset(c, 0, sizeof *c);
    poise_error err;
    if (poise_bvh_read(path, NULL, &c->clip, &err)) {
        CHECK(0, "%s", err.message);
        return;
    }
    if (last > 0 && last < c->clip.nframes) poise_clip_trim(&c->clip, 0, last, NULL);
    poise_rigmap_guess(&c->clip, &c->map);
    poise_fit_clip_options fo;
    poise_fit_clip_options_default(&fo);
    if (poise_fit_clip(&c->clip, &c->map, &fo, &c->fit, &err)) {
        CHECK(0, "fit %s: %s", path, err.message);
        return;
    }
    c->ok = 1;
}

static void fitted_free(fitted *c) {
    poise_fit_clip_result_free(&c->fit);
    poise_clip_free(&c->clip);
}

static void one_layer(poise_edit *e, const char *set, double intensity) {
    poise_edit_init(e);
    e->nlayers = 1;
    e->layer[0].kind = POISE_LAYER_SET;
    poise_error err;
    CHECK(poise_shape_set_builtin(set, &e->layer[0].set, &err) == 0, "%s", err.message);
    poise_curve_constant(&e->layer[0].intensity, intensity);
}

static int restyle_opt(const fitted *c, const poise_edit *e, const poise_restyle_options *o,
                       poise_restyle_result *r) {
    poise_error err;
    int rc =
        poise_restyle(&c->fit.body, c->fit.poses, c->fit.nframes, c->fit.frame_time, e, o, r, &err);
    CHECK(rc == 0, "restyle: %s", err.message);
    return rc;
}

static int restyle(const fitted *c, const poise_edit *e, int force, poise_restyle_result *r) {
    poise_restyle_options ro;
    poise_restyle_options_default(&ro);
    ro.force_solve = force;
    poise_error err;
    int rc = poise_restyle(&c->fit.body, c->fit.poses, c->fit.nframes, c->fit.frame_time, e, &ro, r,
                           &err);
    CHECK(rc == 0, "restyle: %s", err.message);
    return rc;
}

typedef struct style_stats {
    double flexion_deg, head_y;
} style_stats;

static style_stats stats(const poise_body *b, const poise_pose *p, int n) {
    style_stats s = {0, 0};
    for (int f = 0; f < n; f++) {
        s.flexion_deg += poise_trunk_flexion_deg(b, &p[f]) / n;
        poise_fk fk;
        poise_fk_compute(b, &p[f], &fk);
        s.head_y += fk.joint[POISE_HEAD].pos.y / n;
    }
    return s;
}

/* The acceptance figures every restyle on real data must meet. */
static void check_quality(const char *what, const poise_restyle_result *r, int max_pops) {
    check_note("%s: %d frames, %d contact phases, foot slide beyond the source %.4f mm (source's "
               "own %.1f), COM error %.2e m, pops %d (source %d), accel/bound max %.2f, %d "
               "balance failures, %.1f evals/frame, %.0f frames/s",
               what, r->nframes, r->contacts.nphases, r->foot_slide_max_mm,
               r->foot_slide_source_max_mm, r->com_error_max_m, r->pops, r->source_pops,
               r->accel_ratio_max, r->balance_failures, r->balance_evals_mean,
               r->nframes / fmax(r->time_s, 1e-9));
    CHECK(r->contacts.nphases >= 2, "%s: contacts found", what);
    CHECK(r->foot_slide_max_mm <= 2.0, "%s: foot slide %.3f mm", what, r->foot_slide_max_mm);
    CHECK(r->com_error_max_m <= 0.01, "%s: COM error %.4f m", what, r->com_error_max_m);
    CHECK(r->pops <= max_pops, "%s: %d pops (allowed %d)", what, r->pops, max_pops);
}

static void test_identity(const fitted *c) {
    poise_edit e;
    one_layer(&e, "posture", 0);
    poise_restyle_result r;
    if (restyle(c, &e, 1, &r)) return;
    double dmax = 0;
    for (int f = 0; f < r.nframes; f++) {
        dmax = fmax(dmax, poise_v3_dist(r.poses[f].root_pos, c->fit.poses[f].root_pos));
        for (int i = 0; i < POISE_ANGLE_COUNT; i++)
            dmax = fmax(dmax, fabs(r.poses[f].angle[i] - c->fit.poses[f].angle[i]));
    }
    check_note("intensity 0, every frame solved: largest pose change %.2e (m or rad), %d frames",
               dmax, r.frames_solved);
    CHECK(dmax < 1e-6, "solved identity %.3g", dmax);
    /* Onto the source rig: every channel within 1e-4 of the clip's unit. */
    int map[POISE_JOINT_COUNT];
    for (int j = 0; j < POISE_JOINT_COUNT; j++)
        map[j] = c->map.source[j];
    poise_clip out;
    poise_error err;
    CHECK(poise_restyle_transfer(&c->clip, map, &c->fit.body, c->fit.poses, r.poses, r.nframes,
                                 &out, &err) == 0,
          "%s", err.message);
    double chmax = 0;
    for (long i = 0; i < (long)c->clip.nframes * c->clip.nchannels; i++)
        chmax = fmax(chmax, fabs(out.motion[i] - c->clip.motion[i]));
    check_note("intensity 0 on the source rig (solved): largest channel change %.2e", chmax);
    CHECK(chmax <= 1e-4, "source-rig identity %.3g", chmax);
    poise_clip_free(&out);
    poise_restyle_result_free(&r);
    /* Untouched frames are copied: exactly the input. */
    CHECK(restyle(c, &e, 0, &r) == 0, "bypass");
    CHECK(memcmp(r.poses, c->fit.poses, sizeof *r.poses * (size_t)r.nframes) == 0,
          "intensity 0 copies the input exactly");
    CHECK(poise_restyle_transfer(&c->clip, map, &c->fit.body, c->fit.poses, r.poses, r.nframes,
                                 &out, &err) == 0,
          "%s", err.message);
    CHECK(memcmp(out.motion, c->clip.motion,
                 sizeof(double) * (size_t)c->clip.nframes * (size_t)c->clip.nchannels) == 0,
          "source rig identical");
    poise_clip_free(&out);
    poise_restyle_result_free(&r);
    /* Exaggerate 1 is the identity too. */
    poise_edit_init(&e);
    e.exaggerate = 1;
    CHECK(restyle(c, &e, 1, &r) == 0, "exaggerate 1");
    dmax = 0;
    for (int f = 0; f < r.nframes; f++)
        for (int i = 0; i < POISE_ANGLE_COUNT; i++)
            dmax = fmax(dmax, fabs(r.poses[f].angle[i] - c->fit.poses[f].angle[i]));
    check_note("--exaggerate 1 (solved): largest angle change %.2e rad", dmax);
    CHECK(dmax < 1e-4, "exaggerate 1 identity");
    poise_restyle_result_free(&r);
}

/* A posture restyle that changes only joints above the legs keeps the source's
 * other channels exactly when transferred. */
static void test_transfer_untouched(const fitted *c, const poise_restyle_result *r) {
    int map[POISE_JOINT_COUNT];
    for (int j = 0; j < POISE_JOINT_COUNT; j++)
        map[j] = c->map.source[j];
    int mapped_src[512] = {0};
    for (int j = 0; j < POISE_JOINT_COUNT; j++)
        if (map[j] >= 0 && map[j] < 512) mapped_src[map[j]] = 1;
    poise_clip out;
    poise_error err;
    if (poise_restyle_transfer(&c->clip, map, &c->fit.body, c->fit.poses, r->poses, r->nframes,
                               &out, &err)) {
        CHECK(0, "%s", err.message);
        return;
    }
    /* Channels of source joints that play no canonical joint (fingers, toes, extra
     * spine joints) never change. */
    int changed_unmapped = 0, changed = 0;
    for (int k = 0; k < c->clip.njoints; k++) {
        const poise_clip_joint *J = &c->clip.joints[k];
        for (int ch = 0; ch < J->nchannels; ch++)
            for (int f = 0; f < c->clip.nframes; f++) {
                long i = (long)f * c->clip.nchannels + J->first_channel + ch;
                int d = out.motion[i] != c->clip.motion[i];
                changed += d;
                if (k < 512 && !mapped_src[k]) changed_unmapped += d;
            }
    }
    check_note("posture on the source rig: %d channel values changed, %d of unmapped joints",
               changed, changed_unmapped);
    CHECK(changed > 0 && changed_unmapped == 0, "untouched joints keep the source's values");
    CHECK(out.nframes == c->clip.nframes && out.frame_time == c->clip.frame_time,
          "same frames and timing");
    poise_clip_free(&out);
}

/* A left-wrist target d_fwd in front of the frame-40 shoulder (heading frame),
 * 5 cm to the left and d_down below it, held over frames 40-80 (blends 12 in, 5
 * out), the head looking at it. */
static void reach_edit(const fitted *c, double d_fwd, double d_down, poise_edit *e) {
    poise_fk fk;
    poise_fk_compute(&c->fit.body, &c->fit.poses[40], &fk);
    poise_vec3 fwd = poise_quat_rotate(c->fit.poses[40].root_rot, poise_v3(0, 0, 1));
    fwd.y = 0;
    poise_vec3 ez = poise_v3_normalize(fwd), ex = poise_v3(ez.z, 0, -ez.x);
    poise_vec3 target =
        poise_v3_add(fk.joint[POISE_SHOULDER_L].pos,
                     poise_v3_add(poise_v3_scale(ez, d_fwd), poise_v3_scale(ex, 0.05)));
    target.y -= d_down;
    poise_edit_init(e);
    e->nreach = 1;
    e->reach[0].side = POISE_LEFT;
    e->reach[0].target.kind = POISE_POINT_FIXED;
    e->reach[0].target.fixed = target;
    e->reach[0].window = (poise_window){40, 80, 12, 5, POISE_EASE_IN_OUT};
    e->ngaze = 1;
    e->gaze[0].target = e->reach[0].target;
    e->gaze[0].window = e->reach[0].window;
    e->gaze[0].weight = 1;
}

/* Largest frame-to-frame acceleration of the left wrist in the blends (frames
 * 27-41 and 79-84), mm/frame^2, and the source's largest anywhere. */
static void wrist_accel(const fitted *c, const poise_restyle_result *r, double *blend,
                        double *src) {
    *blend = *src = 0;
    for (int f = 1; f + 1 < r->nframes; f++) {
        poise_vec3 p[3], q[3];
        for (int k = 0; k < 3; k++) {
            poise_fk a, b;
            poise_fk_compute(&c->fit.body, &r->poses[f - 1 + k], &a);
            poise_fk_compute(&c->fit.body, &c->fit.poses[f - 1 + k], &b);
            p[k] = a.joint[POISE_WRIST_L].pos, q[k] = b.joint[POISE_WRIST_L].pos;
        }
        double ap = poise_v3_norm(poise_v3_add(poise_v3_sub(p[2], poise_v3_scale(p[1], 2)), p[0]));
        double aq = poise_v3_norm(poise_v3_add(poise_v3_sub(q[2], poise_v3_scale(q[1], 2)), q[0]));
        if ((f >= 27 && f <= 41) || (f >= 79 && f <= 84)) *blend = fmax(*blend, ap * 1000);
        *src = fmax(*src, aq * 1000);
    }
}

/* An eased blend over T frames moving the wrist by D peaks at 6 D / T^2:
 * the ideal peak of the reach's blends (12 frames in, 5 out), mm/frame^2. */
static double ideal_blend_accel(const fitted *c, const poise_edit *e) {
    poise_fk f0, f1;
    poise_fk_compute(&c->fit.body, &c->fit.poses[28], &f0);
    poise_fk_compute(&c->fit.body, &c->fit.poses[85], &f1);
    double d_in = poise_v3_dist(f0.joint[POISE_WRIST_L].pos, e->reach[0].target.fixed);
    double d_out = poise_v3_dist(f1.joint[POISE_WRIST_L].pos, e->reach[0].target.fixed);
    return 1000 * fmax(6 * d_in / (12.0 * 12.0), 6 * d_out / (5.0 * 5.0));
}

static double hold_error(const poise_restyle_result *r, int *frames) {
    double m = 0;
    *frames = 0;
    for (int f = 40; f <= 80; f++) {
        double d = r->reach_error[2 * f + POISE_LEFT];
        if (!isnan(d)) m = fmax(m, d), (*frames)++;
    }
    return m;
}

static void test_reach(const fitted *c) {
    /* Within the arm's reach (0.35 m ahead, 0.15 m below the shoulder): the arm
     * alone reaches it, the torso does not bend. */
    poise_edit e;
    reach_edit(c, 0.35, 0.15, &e);
    poise_restyle_result r, arm_only;
    if (restyle(c, &e, 0, &r)) return;
    int hold_frames;
    double hold_max = hold_error(&r, &hold_frames), wacc_blend, wacc_src;
    wrist_accel(c, &r, &wacc_blend, &wacc_src);
    double ideal = ideal_blend_accel(c, &e);
    check_note(
        "reach + gaze within the arm's reach over frames 40-80 of guide_normal (blends 12 "
        "in, 5 out): wrist error max %.2e m over %d hold frames, reach_error_max_m %.2e, gaze "
        "error %.2f deg; wrist acceleration in the blends %.2f mm/frame^2 (eased-blend ideal "
        "%.2f) vs the source's largest %.2f; pops %d, %.1f torso-help evaluations per reach "
        "frame, %.0f frames/s",
        hold_max, hold_frames, r.reach_error_max_m, r.gaze_error_max_deg, wacc_blend, ideal,
        wacc_src, r.pops, r.reach_evals_mean, r.nframes / fmax(r.time_s, 1e-9));
    CHECK(hold_frames == 41, "reach error on every hold frame (%d)", hold_frames);
    CHECK(hold_max <= 1e-3, "reach within 1 mm (%.3g m)", hold_max);
    CHECK(wacc_blend <= 1.5 * ideal + 2 * wacc_src, "blends smooth");
    CHECK(r.foot_slide_max_mm <= 2.0, "feet planted while reaching");
    /* The one pop: the head at frame 43, just after the gaze blend, holding the
     * gaze point while the chest moves (the source's head is still: its bound
     * is the 20 rad/s^2 floor). */
    CHECK(r.pops <= 1, "no more than one pop outside the blends (%d)", r.pops);
    poise_restyle_options ro;
    poise_restyle_options_default(&ro);
    ro.reach_torso = 0;
    if (!restyle_opt(c, &e, &ro, &arm_only)) {
        CHECK(memcmp(r.poses, arm_only.poses, sizeof *r.poses * (size_t)r.nframes) == 0,
              "a target the arm reaches alone does not bend the torso (poses identical to the "
              "arm-only reach)");
        poise_restyle_result_free(&arm_only);
    }
    poise_restyle_result_free(&r);

    /* Beyond the arm (0.45 m ahead, 0.2 m below): the torso bends just enough. */
    reach_edit(c, 0.45, 0.2, &e);
    if (restyle_opt(c, &e, &ro, &arm_only)) return;
    if (restyle(c, &e, 0, &r)) {
        poise_restyle_result_free(&arm_only);
        return;
    }
    hold_max = hold_error(&r, &hold_frames);
    wrist_accel(c, &r, &wacc_blend, &wacc_src);
    ideal = ideal_blend_accel(c, &e);
    /* How far the torso bent, and where the shoulder ended: the reach penalty is
     * free up to 0.9 of the arm's reach, so a torso bending only as needed puts
     * the shoulder just inside it, not much closer. */
    double bend_max = 0, sh_min = INFINITY, sh_max = 0, full;
    poise_xform id = poise_xform_identity();
    poise_arm_reach(&c->fit.body, POISE_LEFT, &id, poise_v3(0, 0, 0), NULL, &full, NULL);
    for (int f = 40; f <= 80; f++) {
        for (int i = POISE_DOF_ABDOMEN_X; i <= POISE_DOF_CHEST_Z; i++)
            bend_max = fmax(bend_max, fabs(r.poses[f].angle[i - 6] - c->fit.poses[f].angle[i - 6]));
        poise_fk fk;
        poise_fk_compute(&c->fit.body, &r.poses[f], &fk);
        double d = poise_v3_dist(fk.joint[POISE_SHOULDER_L].pos, e.reach[0].target.fixed);
        sh_min = fmin(sh_min, d / full), sh_max = fmax(sh_max, d / full);
    }
    check_note("reach + gaze beyond the arm (torso help) on guide_normal: arm alone misses by %.1f "
               "mm; with the torso %.2e m over %d hold frames; largest spine DOF change %.1f deg; "
               "shoulder-target %.3f-%.3f of the arm's reach (free up to 0.9); wrist acceleration "
               "in the blends %.2f mm/frame^2 (ideal %.2f); pops %d (arm alone %d), COM error "
               "%.1e m, %.0f torso-help evaluations per reach frame, %.0f frames/s",
               arm_only.reach_error_max_m * 1000, hold_max, hold_frames, bend_max / POISE_DEG,
               sh_min, sh_max, wacc_blend, ideal, r.pops, arm_only.pops, r.com_error_max_m,
               r.reach_evals_mean, r.nframes / fmax(r.time_s, 1e-9));
    CHECK(arm_only.reach_error_max_m > 0.02, "the target is beyond the arm alone");
    CHECK(hold_frames == 41 && hold_max <= 1e-3, "torso + arm reach it within 1 mm (%.3g m)",
          hold_max);
    CHECK(bend_max > 5 * POISE_DEG, "the torso bends");
    CHECK(sh_max <= 1.0 && sh_min >= 0.85, "bent only as far as needed (shoulder %.3f-%.3f)",
          sh_min, sh_max);
    CHECK(wacc_blend <= 1.5 * ideal + 2 * wacc_src, "blends smooth");
    CHECK(r.pops <= arm_only.pops, "the bend adds no pops (%d vs %d)", r.pops, arm_only.pops);
    CHECK(r.com_error_max_m <= 0.01 && r.foot_slide_max_mm <= 2.0, "balance and feet held");
    poise_restyle_result_free(&arm_only);
    poise_restyle_result_free(&r);
}

int main(void) {
    const char *data = check_env("POISE_DATA");
    fitted walk_normal, walk_tired, walk_old;
    fit_clip(check_path(data, BANDAI "dataset-1_walk_normal_001.bvh"), &walk_normal, -1);
    if (!walk_normal.ok) return check_done();
    test_identity(&walk_normal);

    /* Posture -0.8 on walk_normal vs the actor's own tired and old walks. */
    poise_edit e;
    one_layer(&e, "posture", -0.8);
    poise_restyle_result r;
    if (!restyle(&walk_normal, &e, 0, &r)) {
        check_quality("posture -0.8 on Bandai walk_normal", &r, 0);
        test_transfer_untouched(&walk_normal, &r);
        fit_clip(check_path(data, BANDAI "dataset-1_walk_tired_001.bvh"), &walk_tired, -1);
        fit_clip(check_path(data, BANDAI "dataset-1_walk_old_001.bvh"), &walk_old, -1);
        style_stats sn = stats(&walk_normal.fit.body, walk_normal.fit.poses, r.nframes);
        style_stats so = stats(&walk_normal.fit.body, r.poses, r.nframes);
        style_stats st = stats(&walk_tired.fit.body, walk_tired.fit.poses, walk_tired.fit.nframes);
        style_stats sl = stats(&walk_old.fit.body, walk_old.fit.poses, walk_old.fit.nframes);
        check_note("mean trunk flexion (deg) / head height (m): walk_normal %.2f / %.3f, ours "
                   "(posture -0.8) %.2f / %.3f, actor's walk_tired %.2f / %.3f, walk_old %.2f / "
                   "%.3f",
                   sn.flexion_deg, sn.head_y, so.flexion_deg, so.head_y, st.flexion_deg, st.head_y,
                   sl.flexion_deg, sl.head_y);
        CHECK(st.flexion_deg > sn.flexion_deg && sl.flexion_deg > sn.flexion_deg,
              "the actor's tired and old walks flex more than the normal one");
        CHECK(so.flexion_deg > sn.flexion_deg + 2, "posture -0.8 raises trunk flexion");
        CHECK(so.head_y < sn.head_y - 0.01, "posture -0.8 lowers the head");
        poise_restyle_result_free(&r);

        /* Exaggeration of walk_tired about the neutral stance. */
        poise_edit_init(&e);
        e.exaggerate = 1.5;
        if (walk_tired.ok && !restyle(&walk_tired, &e, 0, &r)) {
            style_stats sx = stats(&walk_tired.fit.body, r.poses, r.nframes);
            poise_pose rest;
            poise_pose_rest(&walk_tired.fit.body, &rest);
            double neutral = poise_trunk_flexion_deg(&walk_tired.fit.body, &rest);
            double want = neutral + 1.5 * (st.flexion_deg - neutral);
            check_note("exaggerate 1.5 about neutral on walk_tired: mean trunk flexion %.2f -> "
                       "%.2f deg (neutral %.2f, 1.5x offset %.2f); read-back explains %.3f of the "
                       "torso DOFs (residual RMS %.2f deg, max %.2f), lower-body read-back %.1e mm",
                       st.flexion_deg, sx.flexion_deg, neutral, want, r.readback.explained,
                       r.readback.residual_rms_deg, r.readback.residual_max_deg,
                       r.readback.lower_body_error_mm);
            /* The bound: no pop outside blend windows (docs/restyle.md,
             * "Exaggeration": smooth contact weights and a smoothed read-back). */
            check_quality("exaggerate 1.5 on walk_tired", &r, 0);
            CHECK(sx.flexion_deg > st.flexion_deg + 0.5 * (want - st.flexion_deg),
                  "flexion moves toward 1.5x its offset");
            CHECK(fabs(sx.flexion_deg - want) < 0.5 * fabs(want - neutral), "not far past it");
            poise_restyle_result_free(&r);
        }
    }
    fitted_free(&walk_normal);
    fitted_free(&walk_tired);
    fitted_free(&walk_old);

    /* Bow, guide and a CMU walk under posture. */
    const char *more[] = {BANDAI "dataset-1_bow_normal_001.bvh",
                          BANDAI "dataset-1_guide_normal_001.bvh",
                          "cmu-bvh11/resources/131_01.bvh"};
    /* 131_01 is trimmed to its first 300 frames (walk and turn) to keep the fit
     * short. */
    for (int i = 0; i < 3; i++) {
        fitted c;
        fit_clip(check_path(data, more[i]), &c, i == 2 ? 299 : -1);
        if (!c.ok) continue;
        one_layer(&e, "posture", -0.8);
        if (!restyle(&c, &e, 0, &r)) {
            /* CMU 131_01 had 4 pops while the clip fit let its weakly
             * observed ankle Z swing between its limits; the fit now holds
             * such angles to the previous frame (fit/fit_clip.c). */
            check_quality(more[i], &r, 0);
            poise_restyle_result_free(&r);
        }
        if (i == 1) test_reach(&c); /* guide: the actor stands */
        fitted_free(&c);
    }
    return check_done();
}
