/* bench_fit: frames per second of poise_fit_clip (clip refit) on a BVH clip.
 *   bench_fit CLIP.bvh [threads] [repeats]
 * Prints frames, wall time per stage (best run) and frames/s (best of `repeats`,
 * default 3), solver iterations,
 * and the process CPU time per frame (all threads; on a shared machine the wall
 * time mostly measures the load). */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "poise/bvh.h"
#include "poise/fit.h"

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: bench_fit CLIP.bvh [threads] [repeats]\n");
        return 2;
    }
    int threads = argc > 2 ? atoi(argv[2]) : 2, repeats = argc > 3 ? atoi(argv[3]) : 3;
    poise_clip clip;
    poise_error err;
    if (poise_bvh_read(argv[1], NULL, &clip, &err)) {
        fprintf(stderr, "bench_fit: %s\n", err.message);
        return 1;
    }
    poise_rigmap map;
    if (!poise_fit_rigmap_canonical(&clip, &map)) poise_rigmap_guess(&clip, &map);
    poise_fit_clip_options opt;
    poise_fit_clip_options_default(&opt);
    opt.threads = threads;
    if (getenv("BENCH_FIT_NO_PREDICT")) opt.predict = 0;
    if (getenv("BENCH_FIT_MAX_ITERATIONS"))
        opt.max_iterations = atoi(getenv("BENCH_FIT_MAX_ITERATIONS"));
    if (getenv("BENCH_FIT_TOLERANCE")) opt.function_tolerance = atof(getenv("BENCH_FIT_TOLERANCE"));
    if (getenv("BENCH_FIT_GAUSS_NEWTON")) opt.calibration_gauss_newton = 1;
    double best = 1e30, best_cal = 0, best_coarse = 0, best_track = 0, med = 0, mx = 0, it = 0,
           best_cpu = 1e30;
    long iters = 0;
    int rounds = 0;
    for (int r = 0; r < repeats; r++) {
        poise_fit_clip_result res;
        clock_t c0 = clock();
        int rc = poise_fit_clip(&clip, &map, &opt, &res, &err);
        double cpu = (double)(clock() - c0) / CLOCKS_PER_SEC;
        if (cpu < best_cpu) best_cpu = cpu;
        if (rc) {
            fprintf(stderr, "bench_fit: %s\n", err.message);
            return 1;
        }
        if (res.time_s < best)
            best = res.time_s, best_cal = res.calibration_time_s, best_coarse = res.coarse_time_s,
            best_track = res.tracking_time_s;
        iters = res.solver_iterations;
        mx = res.error_max_mm, med = res.error_median_mm, it = res.mean_iterations,
        rounds = res.calibration_rounds;
        poise_fit_clip_result_free(&res);
    }
    printf("clip refit: %d frames, %d threads: %.3f s (coarse %.3f s, calibration %.3f s, %d "
           "rounds, tracking %.3f s), %.0f frames/s; CPU %.2f ms/frame; median error %.2f mm "
           "(max %.1f), %.1f tracking iterations/frame, %.1f solver iterations/frame in all\n",
           clip.nframes, threads, best, best_coarse, best_cal, rounds, best_track,
           clip.nframes / best, 1e3 * best_cpu / clip.nframes, med, mx, it,
           (double)iters / clip.nframes);
    poise_clip_free(&clip);
    return 0;
}
