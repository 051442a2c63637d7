/* Clip fitting (fit/poise/fit.h, poise_fit_clip):
 * 1. canonical -> canonical refit: a smooth synthetic motion on a body with
 *    non-default proportions, written as a canonical-rig clip and fitted back
 *    through the identity map: MPJPE <= 1 mm against the poses that made it
 *    (poise_eval_poses). The joint-angle error is reported, not checked: joint
 *    and end-site positions cannot see a twist about a bone whose child lies on
 *    its axis (head yaw under the head top, wrist roll), so those angles stay
 *    where the damping holds them;
 * 2. every real clip in POISE_DATA (Bandai, CMU both conversions, Mixamo,
 *    bvhio), mapped by its preset, on at most MAX_CLIP_FRAMES frames each
 *    (every k-th frame from the start, no coarser than 30 frames/s, so the test
 *    stays fast, also under AddressSanitizer): median mapped-joint error
 *    <= 20 mm and the output has the sampled clip's frame count;
 * 3. speed: frames per second (wall) and CPU time per frame (all threads) of
 *    the whole fit per clip, reported;
 * 4. bad input: no frames, a map with nothing mappable. */
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "canonical_motion.h"
#include "check.h"
#include "poise/bvh.h"
#include "poise/fit.h"

#define NFRAMES 120

/* Real clips are fitted on at most this many frames, at most MAX_STEP_S apart:
 * every k-th frame (k the smallest stride leaving MAX_CLIP_FRAMES, but no
 * coarser than 30 frames/s, which the frame-to-frame tracking relies on), from
 * the start. Full-length clips (up to 2,752 frames) took minutes. */
#define MAX_CLIP_FRAMES 120
#define MAX_STEP_S (1.0 / 30 + 1e-4)

/* Keeps every stride-th frame of the clip, at most max_frames of them (in
 * place), and scales the frame time to match. Returns the stride. */
static int sample_clip(poise_clip *clip, int max_frames, double max_step_s) {
    int stride = (clip->nframes + max_frames - 1) / max_frames;
    int finest = clip->frame_time > 0 ? (int)(max_step_s / clip->frame_time) : 1;
    if (stride > finest) stride = finest;
    if (stride < 1) stride = 1;
    int kept = 0;
    for (int f = 0; f < clip->nframes && kept < max_frames; f += stride, kept++)
        memmove(clip->motion + (size_t)kept * clip->nchannels,
                clip->motion + (size_t)f * clip->nchannels, sizeof(double) * clip->nchannels);
    clip->nframes = kept;
    clip->frame_time *= stride;
    return stride;
}

static void synth_poses(poise_pose *poses, int n, const poise_body *body) {
    for (int f = 0; f < n; f++) {
        double t = f / 30.0;
        poise_pose *p = &poses[f];
        poise_pose_rest(body, p);
        p->root_pos = poise_v3(0.3 * sin(0.7 * t),
                               body->offset[POISE_PELVIS].y - 0.03 + 0.02 * sin(2.1 * t), 0.5 * t);
        p->root_rot = poise_quat_mul(poise_quat_about(1, 0.8 * sin(0.5 * t)),
                                     poise_quat_about(0, 0.1 * sin(1.3 * t)));
        for (int i = 0; i < POISE_ANGLE_COUNT; i++) {
            double lo, hi;
            poise_dof_limits(6 + i, &lo, &hi);
            double half = 0.3 * (hi - lo) * 0.5;
            double v = half * (sin(0.9 * t + 0.37 * i) * 0.7 + 0.3 * sin(2.3 * t + 1.1 * i));
            if (v < lo) v = lo;
            if (v > hi) v = hi;
            p->angle[i] = v;
        }
    }
}

static void test_canonical_refit(void) {
    poise_body body;
    poise_error err;
    poise_body_init(&body, 1.83, &err);
    poise_body_set_length(&body, POISE_BONE_THIGH_L, 0.47, &err);
    poise_body_set_length(&body, POISE_BONE_FOREARM_R, 0.29, &err);
    poise_pose *poses = malloc(sizeof *poses * NFRAMES);
    synth_poses(poses, NFRAMES, &body);
    poise_clip clip;
    CHECK(poise_canonical_clip_from_poses(&body, poses, NFRAMES, 1.0 / 30, &clip, &err) == 0, "%s",
          err.message);
    poise_rigmap map;
    CHECK(poise_fit_rigmap_canonical(&clip, &map) == 1, "canonical identity map not found");
    poise_fit_clip_options opt;
    poise_fit_clip_options_default(&opt);
    poise_fit_clip_result res;
    int rc = poise_fit_clip(&clip, &map, &opt, &res, &err);
    CHECK(rc == 0, "fit failed: %s", err.message);
    if (!rc) {
        poise_eval_result ev;
        CHECK(poise_eval_poses(&body, poses, &res.body, res.poses, NFRAMES, &ev, NULL, &err) == 0,
              "%s", err.message);
        check_note("canonical refit: MPJPE %.4f mm (max %.4f), angle RMS %.4f deg, root %.4f mm, "
                   "marker median %.4f mm, %.1f iterations/frame, %.0f frames/s",
                   ev.mpjpe_mm, ev.max_error_mm, ev.angle_rms_deg, ev.root_pos_mm,
                   res.error_median_mm, res.mean_iterations, NFRAMES / res.time_s);
        CHECK(ev.mpjpe_mm <= 1.0, "canonical refit MPJPE %.3f mm > 1 mm", ev.mpjpe_mm);
        CHECK(res.nframes == NFRAMES, "frames %d", res.nframes);
        poise_fit_clip_result_free(&res);
    }
    poise_clip_free(&clip);
    free(poses);
}

static const char *const real_clips[] = {
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/"
    "dataset-1_bow_normal_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/"
    "dataset-1_bow_old_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/"
    "dataset-1_bow_proud_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/"
    "dataset-1_bow_tired_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/"
    "dataset-1_byebye_happy_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/"
    "dataset-1_guide_normal_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/"
    "dataset-1_guide_old_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/"
    "dataset-1_respond_normal_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/"
    "dataset-1_walk_normal_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/"
    "dataset-1_walk_old_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/"
    "dataset-1_walk_proud_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-1/data/"
    "dataset-1_walk_tired_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-2/data/"
    "dataset-2_raise-up-both-hands_normal_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-2/data/"
    "dataset-2_raise-up-right-hand_elderly_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-2/data/"
    "dataset-2_walk-turn-left_normal_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-2/data/"
    "dataset-2_walk_elderly_001.bvh",
    "bandai-namco-motiondataset/dataset/Bandai-Namco-Research-Motiondataset-2/data/"
    "dataset-2_wave-left-hand_exhausted_001.bvh",
    "cmu-bvh11/resources/131_01.bvh",
    "cmu-bvh11/resources/scaled_131_01.bvh",
    "assimp-testmodels/test/models/BVH/01_01.bvh",
    "bvh-python/tests/test_freebvh.bvh",
    "bvhio/bvhio/tests/example.bvh",
};

static void test_real_clips(const char *data) {
    long frames_total = 0;
    double time_total = 0, cpu_total = 0, worst = 0;
    for (size_t i = 0; i < sizeof real_clips / sizeof real_clips[0]; i++) {
        const char *path = check_path(data, real_clips[i]);
        poise_clip clip;
        poise_error err;
        if (poise_bvh_read(path, NULL, &clip, &err)) {
            CHECK(0, "cannot read %s: %s", path, err.message);
            continue;
        }
        int source_frames = clip.nframes;
        int stride = sample_clip(&clip, MAX_CLIP_FRAMES, MAX_STEP_S);
        poise_rigmap map;
        poise_rigmap_guess(&clip, &map);
        poise_fit_clip_result res;
        clock_t c0 = clock();
        int rc = poise_fit_clip(&clip, &map, NULL, &res, &err);
        double cpu = (double)(clock() - c0) / CLOCKS_PER_SEC;
        CHECK(rc == 0, "%s: %s", real_clips[i], err.message);
        if (!rc) {
            const char *name = strrchr(real_clips[i], '/') + 1;
            check_note("%-48s %-17s %5d of %5d frames (every %2d): median %5.1f mm, max %6.1f mm, "
                       "at our centres "
                       "%5.1f mm, %4.1f it/frame, %5.0f frames/s, CPU %.2f ms/frame (calibration "
                       "%.0f ms)",
                       name, map.method, res.nframes, source_frames, stride, res.error_median_mm,
                       res.error_max_mm, res.centre_error_median_mm, res.mean_iterations,
                       res.nframes / res.time_s, 1e3 * cpu / res.nframes,
                       1e3 * res.calibration_time_s);
            CHECK(res.error_median_mm <= 20.0, "%s: median error %.1f mm > 20 mm", name,
                  res.error_median_mm);
            CHECK(res.nframes == clip.nframes, "%s: %d frames out of %d", name, res.nframes,
                  clip.nframes);
            if (res.error_median_mm > worst) worst = res.error_median_mm;
            frames_total += res.nframes;
            time_total += res.time_s;
            cpu_total += cpu;
            poise_fit_clip_result_free(&res);
        }
        poise_clip_free(&clip);
    }
    check_note("all real clips: worst median %.1f mm; %ld frames in %.2f s = %.0f frames/s, CPU "
               "%.2f ms/frame (all threads)",
               worst, frames_total, time_total, frames_total / time_total,
               1e3 * cpu_total / frames_total);
}

static void test_bad_input(const char *data) {
    poise_clip clip;
    poise_error err;
    const char *path = check_path(data, "bvhio/bvhio/tests/example.bvh");
    if (poise_bvh_read(path, NULL, &clip, &err)) {
        CHECK(0, "%s", err.message);
        return;
    }
    poise_rigmap map;
    poise_rigmap_clear(&map);
    poise_fit_clip_result res;
    CHECK(poise_fit_clip(&clip, &map, NULL, &res, &err) != 0, "empty map accepted");
    check_note("empty map: %s", err.message);
    CHECK(strstr(err.message, "nothing to fit") != NULL, "message: %s", err.message);
    poise_rigmap_guess(&clip, &map);
    clip.nframes = 0;
    CHECK(poise_fit_clip(&clip, &map, NULL, &res, &err) != 0, "no frames accepted");
    check_note("no frames: %s", err.message);
    poise_clip_free(&clip);
}

int main(void) {
    const char *data = check_env("POISE_DATA");
    test_canonical_refit();
    test_real_clips(data);
    test_bad_input(data);
    return check_done();
}
