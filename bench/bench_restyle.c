/* bench_restyle CLIP.bvh [threads]: restyle frames/s on canonical input.
 * The clip (any rig) is fitted once (its time printed separately, it is not part
 * of the restyle), then restyled repeatedly: a posture layer (-0.8), and reach +
 * gaze over the middle half of the clip with posture (a target the arm reaches,
 * and one beyond it that the torso bends to help). With T threads (default 2)
 * T restyles run at once on copies (a clip library on T cores); frames/s counts
 * every frame of every copy over the wall time. */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "poise/bvh.h"
#include "poise/fit.h"
#include "poise/restyle.h"
#include "poise/rigmap.h"

typedef struct job {
    const poise_fit_clip_result *fit;
    const poise_edit *edit;
    int reps;
    long frames;
    double reach_evals; /* torso-help evaluations per reach frame (last run) */
} job;

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void *run(void *arg) {
    job *j = arg;
    poise_restyle_options ro;
    poise_restyle_options_default(&ro);
    for (int r = 0; r < j->reps; r++) {
        poise_restyle_result res;
        poise_error err;
        if (poise_restyle(&j->fit->body, j->fit->poses, j->fit->nframes, j->fit->frame_time,
                          j->edit, &ro, &res, &err)) {
            fprintf(stderr, "restyle: %s\n", err.message);
            return NULL;
        }
        j->frames += res.nframes;
        j->reach_evals = res.reach_evals_mean;
        poise_restyle_result_free(&res);
    }
    return NULL;
}

static double measure(const poise_fit_clip_result *fit, const poise_edit *e, int threads, int reps,
                      double *reach_evals) {
    job jobs[16];
    pthread_t th[16];
    double t0 = now_s();
    for (int t = 0; t < threads; t++) {
        jobs[t] = (job){fit, e, reps, 0, 0};
        pthread_create(&th[t], NULL, run, &jobs[t]);
    }
    long frames = 0;
    for (int t = 0; t < threads; t++)
        pthread_join(th[t], NULL), frames += jobs[t].frames;
    *reach_evals = jobs[0].reach_evals;
    return frames / (now_s() - t0);
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: bench_restyle CLIP.bvh [threads]\n");
        return 2;
    }
    int threads = argc > 2 ? atoi(argv[2]) : 2;
    if (threads < 1 || threads > 16) threads = 2;
    poise_clip clip;
    poise_error err;
    if (poise_bvh_read(argv[1], NULL, &clip, &err)) {
        fprintf(stderr, "%s\n", err.message);
        return 1;
    }
    poise_rigmap map;
    poise_rigmap_guess(&clip, &map);
    poise_fit_clip_options fo;
    poise_fit_clip_options_default(&fo);
    poise_fit_clip_result fit;
    if (poise_fit_clip(&clip, &map, &fo, &fit, &err)) {
        fprintf(stderr, "fit: %s\n", err.message);
        return 1;
    }
    printf("clip %s: %d frames; fit (not part of the restyle) %.2f s = %.0f frames/s\n", argv[1],
           fit.nframes, fit.time_s, fit.nframes / fit.time_s);

    static poise_edit posture, reach;
    poise_edit_init(&posture);
    posture.nlayers = 1;
    posture.layer[0].kind = POISE_LAYER_SET;
    poise_shape_set_builtin("posture", &posture.layer[0].set, &err);
    poise_curve_constant(&posture.layer[0].intensity, -0.8);
    reach = posture;
    poise_fk fk;
    int mid = fit.nframes / 2;
    poise_fk_compute(&fit.body, &fit.poses[mid], &fk);
    reach.nreach = 1;
    reach.reach[0].side = POISE_LEFT;
    reach.reach[0].target.kind = POISE_POINT_JOINT; /* follows the body: the other hand's */
    reach.reach[0].target.target = POISE_WRIST_R;
    reach.reach[0].target.offset = poise_v3(0.15, 0.1, 0.1);
    reach.reach[0].window =
        (poise_window){fit.nframes / 4.0, 3 * fit.nframes / 4.0, 10, 10, POISE_EASE_IN_OUT};
    reach.ngaze = 1;
    reach.gaze[0].target = reach.reach[0].target;
    reach.gaze[0].window = reach.reach[0].window;
    reach.gaze[0].weight = 1;
    /* Beyond the arm: a point following the pelvis, 0.45 m ahead of the mid
     * frame's left shoulder and 0.2 m below it (the torso bends to help). */
    static poise_edit bend;
    bend = reach;
    poise_vec3 ez = poise_quat_rotate(fit.poses[mid].root_rot, poise_v3(0, 0, 1));
    ez.y = 0;
    ez = poise_v3_normalize(ez);
    bend.reach[0].target.target = POISE_PELVIS;
    bend.reach[0].target.offset =
        poise_v3_add(poise_v3_sub(fk.joint[POISE_SHOULDER_L].pos, fk.joint[POISE_PELVIS].pos),
                     poise_v3_add(poise_v3_scale(ez, 0.45), poise_v3(0, -0.2, 0)));
    bend.gaze[0].target = bend.reach[0].target;
    int reps = (int)ceil(20000.0 / fit.nframes);
    for (int t = 1; t <= threads; t += threads > 1 ? threads - 1 : 1) {
        double ea, eb, ec;
        double a = measure(&fit, &posture, t, reps, &ea);
        double b = measure(&fit, &reach, t, reps, &eb);
        double c = measure(&fit, &bend, t, reps, &ec);
        printf("%d thread%s: posture -0.8 %.0f frames/s; posture + reach + gaze %.0f frames/s "
               "(%.0f torso-help evaluations per reach frame); posture + reach beyond the arm + "
               "gaze %.0f frames/s (%.0f)\n",
               t, t > 1 ? "s" : "", a, b, eb, c, ec);
        if (threads == 1) break;
    }
    poise_fit_clip_result_free(&fit);
    poise_clip_free(&clip);
    return 0;
}
