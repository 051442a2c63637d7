/* bench_render [camera-frames] [threads]: camera-frames per second of the software
 * renderer (data-synthetic/render.h) on a studio4-like load: 4 cameras 1280x720 with mild
 * lens distortion around the canonical body in motion with 24 tags, 2x supersampling, sensor
 * noise, no motion blur. Each thread owns a renderer and takes every T-th camera-frame
 * (fixed partitioning). Prints wall-clock frames/s and CPU milliseconds per frame. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "render.h"

#define NCAM 4

typedef struct job {
    int index, nthreads, nframes;
    const poise_body *body;
    const poise_render_tag *tags;
    int ntags;
    const poise_camera *cams;
    double cpu_s;
    int failed;
} job;

static double now(clockid_t id) {
    struct timespec t;
    clock_gettime(id, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static void *worker(void *arg) {
    job *j = arg;
    poise_render_options opt;
    poise_render_options_default(&opt);
    opt.noise_sigma = 2;
    poise_renderer *r = NULL;
    poise_error err;
    if (poise_renderer_create(&opt, &r, &err)) {
        j->failed = 1;
        return NULL;
    }
    uint8_t *px = malloc(1280 * 720);
    double vis[64];
    double t0 = now(CLOCK_THREAD_CPUTIME_ID);
    for (int k = j->index; k < j->nframes; k += j->nthreads) {
        int frame = k / NCAM, cam = k % NCAM;
        poise_pose pose;
        poise_pose_rest(j->body, &pose);
        double t = frame / 30.0;
        pose.root_rot = poise_quat_about(1, 0.5 * t);
        pose.angle[POISE_DOF_SHOULDER_L_Z - 6] = 0.6 + 0.4 * sin(2 * t);
        pose.angle[POISE_DOF_ELBOW_R_X - 6] = -0.8 - 0.5 * sin(3 * t);
        pose.angle[POISE_DOF_CHEST_X - 6] = 0.2 * sin(t);
        poise_render_subframe sf = {j->body, &pose, j->tags, j->ntags, NULL, 0};
        if (poise_render_frame(r, &j->cams[cam], &sf, 1, (uint64_t)k, px, vis, &err)) {
            fprintf(stderr, "bench_render: %s\n", err.message);
            j->failed = 1;
            break;
        }
    }
    j->cpu_s = now(CLOCK_THREAD_CPUTIME_ID) - t0;
    free(px);
    poise_renderer_destroy(r);
    return NULL;
}

int main(int argc, char **argv) {
    int nframes = argc > 1 ? atoi(argv[1]) : 120, nthreads = argc > 2 ? atoi(argv[2]) : 2;
    if (nframes < 1 || nthreads < 1 || nthreads > 64) {
        fprintf(stderr, "usage: bench_render [camera-frames] [threads]\n");
        return 2;
    }
    poise_body body;
    poise_error err;
    poise_body_init(&body, 1.78, &err);
    poise_capsule caps[POISE_CAPSULE_MAX];
    int nc = poise_body_capsules(&body, caps);
    poise_render_tag tags[64];
    int nt = 0;
    for (int i = 0; i < nc && nt < 24; i++)
        for (int a = 0; a < 2 && nt < 24; a++) {
            poise_render_tag *t = &tags[nt];
            t->id = nt, t->joint = caps[i].joint, t->size = 0.07, t->backing = 0.01;
            t->pose = poise_capsule_surface_pose(&caps[i], 0.5, a * POISE_PI, 0, 0.002);
            nt++;
        }
    poise_camera cams[NCAM];
    static const double k1[NCAM] = {-0.06, -0.05, -0.07, -0.055};
    for (int c = 0; c < NCAM; c++) {
        poise_camera_init(&cams[c], "cam", 1280, 720, 70 * POISE_DEG);
        cams[c].dist[0] = k1[c], cams[c].dist[1] = 0.015;
        double az = c * POISE_PI / 2 + 0.4;
        poise_camera_look_at(&cams[c], poise_v3(3.2 * sin(az), 1.5, 3.2 * cos(az)),
                             poise_v3(0, 1.0, 0), poise_v3(0, 1, 0));
    }
    job jobs[64];
    pthread_t th[64];
    double w0 = now(CLOCK_MONOTONIC);
    for (int i = 0; i < nthreads; i++) {
        jobs[i] = (job){i, nthreads, nframes, &body, tags, nt, cams, 0, 0};
        pthread_create(&th[i], NULL, worker, &jobs[i]);
    }
    double cpu = 0;
    int failed = 0;
    for (int i = 0; i < nthreads; i++) {
        pthread_join(th[i], NULL);
        cpu += jobs[i].cpu_s;
        failed |= jobs[i].failed;
    }
    double wall = now(CLOCK_MONOTONIC) - w0;
    printf("bench_render: %d camera-frames 1280x720, supersample 2, %d tags, %d thread(s): "
           "%.1f camera-frames/s wall, %.1f ms CPU per frame (%.1f frames/s per core)\n",
           nframes, nt, nthreads, nframes / wall, 1e3 * cpu / nframes, nframes / cpu);
    return failed;
}
