/* bench_track DIR [threads] [full_every] [option value]...: tag tracking speed and
 * recall on a `poise synth` output directory (DIR/rig.json, DIR/<camera>.avi,
 * DIR/truth_corners.csv). Runs the tracker full-frame and in ROI mode and prints,
 * for each: camera-frames per second (decode included), recall over truth tags
 * that are >= 90% visible and >= 20 px wide, and over all >= 90% visible, corner
 * error (RMS, max) on matched tags, tags with a corner > 2 px off, and detections
 * matching no visible truth tag. Options (as poise track's): --decimate D,
 * --upsample N, --min-white-black-diff N, --follow N, --refine-corners 0|1. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "poise/rig.h"
#include "poise/track.h"
#include "poise/tracks.h"
#include "poise/video.h"
#include "track_decode.h" /* capture's private grey MJPG decoder, timed below */

typedef struct truth_row {
    poise_track_row r;
    double visible;
} truth_row;

static int load_truth(const char *path, truth_row **out, size_t *n) {
    FILE *fp = fopen(path, "r");
    if (!fp) return -1;
    char line[1024];
    size_t cap = 1024;
    *n = 0;
    *out = malloc(cap * sizeof **out);
    while (fgets(line, sizeof line, fp)) {
        truth_row t;
        poise_track_row *r = &t.r;
        if (sscanf(line, "%d,%d,%d,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &r->frame, &r->camera,
                   &r->tag_id, &r->corners[0][0], &r->corners[0][1], &r->corners[1][0],
                   &r->corners[1][1], &r->corners[2][0], &r->corners[2][1], &r->corners[3][0],
                   &r->corners[3][1], &r->margin, &t.visible) != 13)
            continue;
        if (*n == cap) *out = realloc(*out, (cap *= 2) * sizeof **out);
        (*out)[(*n)++] = t;
    }
    fclose(fp);
    return 0;
}

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* CPU seconds of the whole process (all threads): on a shared machine the wall
 * clock measures the neighbours; CPU time / threads is what the run would take on
 * that many idle cores. */
static double cpu_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* Frames decoded beforehand: measures detection alone. */
typedef struct mem_source {
    poise_image *frames;
    int n, next;
} mem_source;

static int mem_read(void *ctx, poise_image *frame, poise_error *err) {
    (void)err;
    mem_source *m = ctx;
    if (m->next >= m->n) return 0;
    const poise_image *src = &m->frames[m->next++];
    if (frame->width != src->width || frame->height != src->height) {
        poise_image_free(frame);
        frame->data = malloc((size_t)src->stride * src->height);
        frame->width = src->width, frame->height = src->height, frame->stride = src->stride;
    }
    memcpy(frame->data, src->data, (size_t)src->stride * src->height);
    return 1;
}

static const poise_track_row *find(const poise_tracks *t, int f, int c, int id) {
    for (size_t i = 0; i < t->count; i++) /* small files: linear is fine */
        if (t->rows[i].frame == f && t->rows[i].camera == c && t->rows[i].tag_id == id)
            return &t->rows[i];
    return NULL;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: bench_track DIR [threads]\n");
        return 2;
    }
    const char *dir = argv[1];
    int threads = argc > 2 && argv[2][0] != '-' ? atoi(argv[2]) : 2;
    int full_every = argc > 3 && argv[3][0] != '-' ? atoi(argv[3]) : 0; /* 0: the default */
    poise_track_options base;
    poise_track_options_default(&base);
    for (int i = 2; i + 1 < argc; i++) {
        const char *a = argv[i], *v = argv[i + 1];
        if (a[0] != '-') continue;
        if (!strcmp(a, "--decimate"))
            base.tag.decimate = atof(v);
        else if (!strcmp(a, "--upsample"))
            base.tag.upsample = atoi(v);
        else if (!strcmp(a, "--min-white-black-diff"))
            base.tag.min_white_black_diff = atoi(v);
        else if (!strcmp(a, "--follow"))
            base.follow = atoi(v);
        else if (!strcmp(a, "--refine-corners"))
            base.refine_corners = atoi(v);
        else {
            fprintf(stderr, "bench_track: unknown option %s\n", a);
            return 2;
        }
        printf("%s %s ", a, v);
        i++;
    }
    char path[1024];
    poise_rig rig;
    poise_error err;
    snprintf(path, sizeof path, "%s/rig.json", dir);
    if (poise_rig_load(path, &rig, &err)) {
        fprintf(stderr, "%s\n", err.message);
        return 1;
    }
    char **videos = calloc((size_t)rig.ncameras, sizeof *videos);
    for (int c = 0; c < rig.ncameras; c++) {
        videos[c] = malloc(1024);
        snprintf(videos[c], 1024, "%s/%s.avi", dir, rig.cameras[c].name);
    }
    truth_row *truth;
    size_t ntruth;
    snprintf(path, sizeof path, "%s/truth_corners.csv", dir);
    if (load_truth(path, &truth, &ntruth)) {
        fprintf(stderr, "%s: cannot read\n", path);
        return 1;
    }
    printf("bench_track %s: %d cameras %dx%d, %d threads\n", dir, rig.ncameras,
           rig.cameras[0].width, rig.cameras[0].height, threads);
    double full_recall = 0, full_fps = 0;
    for (int mode = 0; mode < 2; mode++) {
        poise_track_options o = base;
        o.threads = threads;
        o.roi = mode;
        if (full_every > 0) o.full_every = full_every;
        poise_tracks t = {0};
        poise_track_stats st;
        double t0 = now_s(), c0 = cpu_s();
        if (poise_track_videos((const char *const *)videos, rig.ncameras, NULL, NULL, &o, &t, &st,
                               &err)) {
            fprintf(stderr, "%s\n", err.message);
            return 1;
        }
        double secs = now_s() - t0, cpu = cpu_s() - c0;
        long want = 0, got = 0, extra = 0, want_all = 0, got_all = 0, off2 = 0;
        double se = 0, emax = 0;
        long ne = 0;
        for (size_t i = 0; i < ntruth; i++) {
            const truth_row *tr = &truth[i];
            if (tr->visible < 0.9) continue;
            int big = tr->r.margin >= 20;
            want += big, want_all++;
            const poise_track_row *d = find(&t, tr->r.frame, tr->r.camera, tr->r.tag_id);
            if (!d) continue;
            got += big, got_all++;
            double worst = 0;
            for (int k = 0; k < 4; k++) {
                double e = hypot(d->corners[k][0] - tr->r.corners[k][0],
                                 d->corners[k][1] - tr->r.corners[k][1]);
                worst = fmax(worst, e);
                if (big) se += e * e, ne++, emax = fmax(emax, e);
            }
            off2 += worst > 2;
        }
        for (size_t i = 0; i < t.count; i++) {
            int ok = 0;
            for (size_t j = 0; j < ntruth && !ok; j++)
                ok = truth[j].r.frame == t.rows[i].frame && truth[j].r.camera == t.rows[i].camera &&
                     truth[j].r.tag_id == t.rows[i].tag_id && truth[j].visible > 0;
            extra += !ok;
        }
        double recall = want ? (double)got / want : 0, fps = st.frames / (cpu / threads);
        printf("%-10s %7.1f camera-frames/s (CPU time / %d threads; wall %.1f)  recall %.4f "
               "(%ld/%ld)  corner RMS %.3f px max %.2f "
               "px  unmatched %ld  full passes %ld, ROI passes %ld, ROI area %.1f%%\n"
               "           all >= 90 %% visible: recall %.4f (%ld/%ld, %.2f a camera-frame), %ld "
               "with a corner > 2 px off; followed %ld\n",
               mode ? "ROI" : "full-frame", fps, threads, st.frames / secs, recall, got, want,
               ne ? sqrt(se / ne) : 0, emax, extra, st.full_passes, st.roi_passes,
               100 * st.roi_area, want_all ? (double)got_all / want_all : 0, got_all, want_all,
               st.frames ? (double)got_all / st.frames : 0, off2, st.followed);
        if (!mode) {
            full_recall = recall, full_fps = fps;
        } else {
            printf("ROI / full-frame: speed x%.2f, recall %.2f%% of full-frame\n", fps / full_fps,
                   100 * recall / (full_recall > 0 ? full_recall : 1));
        }
        poise_tracks_free(&t);
    }
    /* Detection alone on camera 0's frames, decoded beforehand (the copy into the
     * tracker's buffer, ~0.1 ms a frame, is the only overhead left). */
    {
        poise_video_reader *r;
        if (poise_video_reader_open(videos[0], &r, &err)) return 1;
        mem_source m = {calloc(600, sizeof(poise_image)), 0, 0};
        while (m.n < 600 && poise_video_reader_read_gray(r, &m.frames[m.n], &err) == 1)
            m.n++;
        poise_video_reader_close(r);
        double fps[2];
        long full[2];
        for (int mode = 0; mode < 2; mode++) {
            poise_track_options o = base;
            o.threads = threads, o.roi = mode;
            if (full_every > 0) o.full_every = full_every;
            m.next = 0;
            poise_frame_source src = {&m, mem_read, "memory"};
            poise_tracks t = {0};
            poise_track_stats st;
            double t0 = cpu_s();
            if (poise_track_sources(&src, 1, &o, &t, &st, &err)) return 1;
            fps[mode] = st.frames / ((cpu_s() - t0) / threads);
            full[mode] = (long)t.count;
            poise_tracks_free(&t);
        }
        printf(
            "detection only (%s, %d frames in memory): full-frame %.1f, ROI %.1f camera-frames/s "
            "(x%.2f; %.2f vs %.2f CPU-ms/frame on %d threads), detections %ld vs %ld\n",
            rig.cameras[0].name, m.n, fps[0], fps[1], fps[1] / fps[0], 1e3 * threads / fps[0],
            1e3 * threads / fps[1], threads, full[0], full[1]);
        for (int i = 0; i < m.n; i++)
            poise_image_free(&m.frames[i]);
        free(m.frames);
    }
    /* Decoding alone, one thread, camera 0: FFmpeg to BGR + grey conversion
     * (poise_video_reader) against the tracker's grey MJPG path. */
    {
        poise_image img = {0};
        poise_video_reader *r;
        if (poise_video_reader_open(videos[0], &r, &err)) return 1;
        int n = 0;
        double t0 = cpu_s();
        while (poise_video_reader_read_gray(r, &img, &err) == 1)
            n++;
        double bgr_ms = 1e3 * (cpu_s() - t0) / (n ? n : 1);
        poise_video_reader_close(r);
        track_mjpg_reader *g;
        double grey_ms = NAN;
        if (track_mjpg_open(videos[0], &g, &err) == 0) {
            int m = 0;
            t0 = cpu_s();
            while (track_mjpg_read_gray(g, &img, &err) == 1)
                m++;
            grey_ms = 1e3 * (cpu_s() - t0) / (m ? m : 1);
            track_mjpg_close(g);
        }
        poise_image_free(&img);
        printf("decode only (%s, %d frames, 1 thread): BGR + conversion %.2f ms/frame, grey MJPG "
               "%.2f ms/frame\n",
               rig.cameras[0].name, n, bgr_ms, grey_ms);
    }
    for (int c = 0; c < rig.ncameras; c++)
        free(videos[c]);
    free(videos), free(truth);
    poise_rig_free(&rig);
    return 0;
}
