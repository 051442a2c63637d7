/* The synthetic sequence generator (see synth.h). */
#define _POSIX_C_SOURCE 200809L
#include "synth.h"

#include <errno.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "calib.h"
#include "poise/canonical_bvh.h"
#include "layout.h"
#include "poise/atomic_file.h"
#include "poise/bvh.h"
#include "poise/rig.h"
#include "poise/video.h"
#include "render.h"
#include "rng.h"
#include "synth_internal.h"

void poise_synth_options_default(poise_synth_options *opt) {
    memset(opt, 0, sizeof *opt);
    opt->threads = 2;
    opt->calibration = -1;
    opt->videos = 1;
}

int poise_synth_mkdirs(const char *dir, poise_error *err) {
    char buf[4096];
    if (snprintf(buf, sizeof buf, "%s", dir) >= (int)sizeof buf)
        return poise_error_set(err, "%s: path too long", dir);
    for (char *p = buf + 1;; p++) {
        if (*p == '/' || *p == '\0') {
            char c = *p;
            *p = '\0';
            if (mkdir(buf, 0777) && errno != EEXIST)
                return poise_error_set(err, "%s: cannot create directory: %s", buf,
                                       strerror(errno));
            *p = c;
            if (!c) break;
        }
    }
    struct stat st;
    if (stat(dir, &st) || !S_ISDIR(st.st_mode))
        return poise_error_set(err, "%s: not a directory", dir);
    return 0;
}

uint64_t synth_seed(uint64_t seed, int frame, int camera, int purpose) {
    poise_rng r = poise_rng_derive(seed, ((uint64_t)purpose << 48) ^ ((uint64_t)camera << 32) ^
                                             (uint64_t)(uint32_t)frame);
    return poise_rng_next(&r);
}

/* ---- parallel rendering ---- */

typedef struct worker {
    poise_renderer *r;
    synth_unit *units;
    int n, k, stride, rc;
    poise_error err;
} worker;

static void *work(void *arg) {
    worker *w = arg;
    for (int i = w->k; i < w->n && !w->rc; i += w->stride) {
        synth_unit *u = &w->units[i];
        w->rc = poise_render_frame(w->r, u->cam, u->subs, u->nsub, u->seed, u->pixels, u->visible,
                                   &w->err);
    }
    return NULL;
}

int synth_render_units(poise_renderer **renderers, int nthreads, synth_unit *units, int n,
                       poise_error *err) {
    worker w[16];
    pthread_t th[16];
    if (nthreads < 1) nthreads = 1;
    if (nthreads > 16) nthreads = 16;
    int started = 0;
    for (int k = 0; k < nthreads; k++) {
        w[k].r = renderers[k], w[k].units = units, w[k].n = n, w[k].k = k;
        w[k].stride = nthreads, w[k].rc = 0;
        w[k].err.message[0] = '\0';
    }
    for (int k = 1; k < nthreads; k++)
        if (pthread_create(&th[k], NULL, work, &w[k]) == 0)
            started = k;
        else
            break;
    if (started < nthreads - 1) { /* could not start every thread: do their share here */
        for (int k = started + 1; k < nthreads; k++)
            work(&w[k]);
    }
    work(&w[0]);
    for (int k = 1; k <= started; k++)
        pthread_join(th[k], NULL);
    for (int k = 0; k < nthreads; k++)
        if (w[k].rc) {
            if (err) *err = w[k].err;
            return -1;
        }
    return 0;
}

/* ---- truth corners ---- */

void synth_corners_header(FILE *fp, const char *what, int ncameras, const poise_camera *cams,
                          int nframes) {
    fprintf(fp, "# poise tracks v1 (synthetic truth: %s)\n", what);
    fprintf(fp, "# pixels: OpenCV pixel-centre convention, (0,0) = centre of the top-left pixel "
                "(AprilTag 3.3 detections are 0.5 px larger on both axes)\n");
    fprintf(fp, "# corners: AprilTag order (upright tag: bottom-left, bottom-right, top-right, "
                "top-left)\n");
    fprintf(fp, "# family: tag36h11\n");
    fprintf(fp, "# cameras: %d (", ncameras);
    for (int c = 0; c < ncameras; c++)
        fprintf(fp, "%s%s", c ? " " : "", cams[c].name);
    fprintf(fp, ")\n# frames: %d\n", nframes);
    fprintf(fp, "# margin: projected side length of the black square, pixels (mean of the four "
                "sides), not a detector margin\n");
    fprintf(fp, "# visible: fraction of the black square unoccluded and inside the image, 0..1\n");
    fprintf(fp, "frame,camera,tag_id,x0,y0,x1,y1,x2,y2,x3,y3,margin,visible\n");
}

void synth_corners_rows(FILE *fp, int frame, int camera, const poise_camera *cam,
                        const poise_render_tag *tags, int ntags, const poise_fk *fk,
                        const double *visible) {
    for (int i = 0; i < ntags; i++) {
        double px[4][2];
        poise_tag_corners_px(cam, &tags[i], fk, px);
        double side = 0;
        for (int k = 0; k < 4; k++)
            side += hypot(px[(k + 1) % 4][0] - px[k][0], px[(k + 1) % 4][1] - px[k][1]);
        fprintf(fp, "%d,%d,%d", frame, camera, tags[i].id);
        for (int k = 0; k < 4; k++)
            fprintf(fp, ",%.6f,%.6f", px[k][0], px[k][1]);
        fprintf(fp, ",%.6f,%.6f\n", 0.25 * side, visible ? visible[i] : 0.0);
    }
}

/* ---- the sequence ---- */

static char *join(const char *dir, const char *name) {
    size_t n = strlen(dir) + strlen(name) + 2;
    char *s = malloc(n);
    if (s) snprintf(s, n, "%s/%s", dir, name);
    return s;
}

/* Layout text -> layout, so the in-memory truth is exactly what the file says. */
static int write_and_reload_layout(const char *path, const poise_layout *l, poise_layout *out,
                                   poise_error *err) {
    char *text = poise_layout_format(l, err);
    if (!text) return -1;
    int rc = poise_atomic_write(path, text, strlen(text), err);
    if (!rc) rc = poise_layout_parse(text, strlen(text), path, out, err);
    free(text);
    return rc;
}

/* Samples the motion at every frame, writes truth.bvh and reads it back. */
static int truth_motion(const poise_scene *s, int nframes, const char *path, poise_pose *poses,
                        poise_error *err) {
    for (int f = 0; f < nframes; f++)
        if (poise_motion_sample(&s->motion, &s->body, f / s->fps, &poses[f], err)) return -1;
    poise_clip clip;
    if (poise_canonical_clip(&s->body, poses, nframes, 1.0 / s->fps, POISE_UNIT_CM, &clip, err))
        return -1;
    int rc = poise_bvh_write(path, &clip, NULL, err);
    poise_clip_free(&clip);
    if (rc) return -1;
    poise_bvh_read_options ro;
    poise_bvh_read_options_default(&ro);
    ro.unit = POISE_UNIT_CM;
    if (poise_bvh_read(path, &ro, &clip, err)) return -1;
    rc = clip.nframes == nframes ? poise_canonical_poses(&clip, poses, err)
                                 : poise_error_set(err, "%s: read back %d frames, wrote %d", path,
                                                   clip.nframes, nframes);
    poise_clip_free(&clip);
    return rc;
}

/* Render options of a scene. */
void synth_render_options(const poise_scene *s, poise_render_options *ro) {
    poise_render_options_default(ro);
    ro->supersample = s->render.supersample;
    ro->noise_sigma = s->render.noise;
    ro->gain = s->render.gain;
    ro->floor = s->render.floor;
}

static int run_sequence(const poise_scene *s, const char *dir, int nframes, uint64_t seed,
                        const poise_synth_options *opt, poise_renderer **rs, int nthreads,
                        poise_synth_report *rep, poise_error *err) {
    int rc = -1, ncam = s->rig.ncameras;
    char *p_layout = join(dir, "layout.json"), *p_true = join(dir, "placements_true.json");
    char *p_bvh = join(dir, "truth.bvh"), *p_rig = join(dir, "rig.json");
    char *p_csv = join(dir, "truth_corners.csv");
    poise_layout nominal = {0}, perturbed = {0}, truth = {0}, nominal_back = {0};
    poise_pose *poses = calloc((size_t)nframes, sizeof *poses);
    poise_render_tag *tags = NULL;
    poise_video_writer *writers[16] = {0};
    const int chunk = 4; /* frames per parallel batch */
    synth_unit *units = calloc((size_t)chunk * (size_t)ncam, sizeof *units);
    poise_render_subframe *subs = NULL;
    poise_pose *subposes = NULL;
    uint8_t *pix = NULL;
    double *vis = NULL;
    poise_atomic_file csv = {0};
    int nsub = s->render.blur_subframes;
    if (!p_layout || !p_true || !p_bvh || !p_rig || !p_csv || !poses || !units) {
        poise_error_set(err, "out of memory");
        goto done;
    }

    /* Tags: nominal, true (perturbed), both written and read back. */
    if (s->layout_path ? poise_layout_load(s->layout_path, &nominal, err)
                       : poise_layout_default(&s->body, s->first_id, s->size_scale, &nominal, err))
        goto done;
    if (poise_layout_perturb(&nominal, &s->body, seed, &s->perturb, &perturbed, err) ||
        write_and_reload_layout(p_layout, &nominal, &nominal_back, err) ||
        write_and_reload_layout(p_true, &perturbed, &truth, err))
        goto done;
    int ntags = truth.ntags;
    tags = calloc((size_t)(ntags ? ntags : 1), sizeof *tags);
    if (!tags) goto oom;
    for (int i = 0; i < ntags; i++) {
        tags[i].id = truth.tags[i].id;
        tags[i].joint = truth.tags[i].joint;
        tags[i].pose = truth.tags[i].pose;
        tags[i].size = truth.tags[i].size;
        tags[i].backing = poise_layout_backing(truth.tags[i].size);
    }

    /* Motion and cameras. */
    if (truth_motion(s, nframes, p_bvh, poses, err) || poise_rig_save(p_rig, &s->rig, err))
        goto done;

    rep->frames = nframes, rep->cameras = ncam, rep->tags = ntags;
    size_t npix = 0;
    for (int c = 0; c < ncam; c++) {
        size_t n = (size_t)s->rig.cameras[c].width * (size_t)s->rig.cameras[c].height;
        if (n > npix) npix = n;
    }
    pix = malloc(npix * (size_t)chunk * (size_t)ncam);
    vis = calloc((size_t)chunk * (size_t)ncam * (size_t)(ntags ? ntags : 1), sizeof *vis);
    subs = calloc((size_t)chunk * (size_t)nsub, sizeof *subs);
    subposes = calloc((size_t)chunk * (size_t)nsub, sizeof *subposes);
    if (!pix || !vis || !subs || !subposes) goto oom;

    if (opt->videos)
        for (int c = 0; c < ncam; c++) {
            char name[POISE_CAMERA_NAME_MAX + 8];
            snprintf(name, sizeof name, "%s.avi", s->rig.cameras[c].name);
            char *path = join(dir, name);
            if (!path) goto oom;
            int orc =
                poise_video_writer_open(path, s->rig.cameras[c].width, s->rig.cameras[c].height,
                                        s->fps, s->render.quality, &writers[c], err);
            free(path);
            if (orc) goto done;
        }
    if (poise_atomic_open(&csv, p_csv, err)) goto done;
    synth_corners_header(csv.fp, s->name, ncam, s->rig.cameras, nframes);

    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (int f0 = 0; f0 < nframes; f0 += chunk) {
        int nf = nframes - f0 < chunk ? nframes - f0 : chunk;
        /* Sub-frame states over each frame's exposure; the centre one is the truth. */
        for (int i = 0; i < nf; i++) {
            int f = f0 + i;
            for (int k = 0; k < nsub; k++) {
                poise_pose *pp = &subposes[i * nsub + k];
                double dt = nsub > 1 ? s->render.shutter / s->fps * ((k + 0.5) / nsub - 0.5) : 0;
                if (k == nsub / 2)
                    *pp = poses[f];
                else if (poise_motion_sample(&s->motion, &s->body, f / s->fps + dt, pp, err))
                    goto done;
                poise_render_subframe *sf = &subs[i * nsub + k];
                sf->body = &s->body, sf->pose = pp, sf->tags = tags, sf->ntags = ntags;
                sf->tris = NULL, sf->ntris = 0;
            }
        }
        /* Rendered even without videos: `visible` comes from the renderer. */
        int nu = 0;
        for (int i = 0; i < nf; i++)
            for (int c = 0; c < ncam; c++, nu++) {
                synth_unit *u = &units[nu];
                u->cam = &s->rig.cameras[c];
                u->subs = &subs[i * nsub];
                u->nsub = nsub;
                u->seed = synth_seed(seed, f0 + i, c, 1);
                u->pixels = pix + (size_t)nu * npix;
                u->visible = vis + (size_t)nu * (size_t)(ntags ? ntags : 1);
            }
        if (synth_render_units(rs, nthreads, units, nu, err)) goto done;
        for (int i = 0; i < nf; i++) {
            poise_fk fk;
            poise_fk_compute(&s->body, &poses[f0 + i], &fk);
            for (int c = 0; c < ncam; c++) {
                synth_unit *u = &units[i * ncam + c];
                synth_corners_rows(csv.fp, f0 + i, c, &s->rig.cameras[c], tags, ntags, &fk,
                                   u->visible);
                if (writers[c]) {
                    poise_image img = {u->cam->width, u->cam->height, u->cam->width, u->pixels};
                    if (poise_video_writer_write_gray(writers[c], &img, err)) goto done;
                }
            }
        }
        rep->camera_frames += (long)nf * ncam;
        if (opt->progress) opt->progress(opt->progress_ctx, "render", f0 + nf, nframes);
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    rep->render_seconds =
        (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    if (poise_atomic_commit(&csv, err)) goto done;
    csv.fp = NULL;
    for (int c = 0; c < ncam; c++) {
        if (writers[c] && poise_video_writer_close(writers[c], err)) {
            writers[c] = NULL;
            goto done;
        }
        writers[c] = NULL;
    }
    rc = 0;
    goto done;
oom:
    poise_error_set(err, "out of memory");
done:
    if (csv.fp) poise_atomic_abort(&csv);
    for (int c = 0; c < 16; c++)
        poise_video_writer_abort(writers[c]);
    poise_layout_free(&nominal);
    poise_layout_free(&nominal_back);
    poise_layout_free(&perturbed);
    poise_layout_free(&truth);
    free(tags), free(poses), free(units), free(subs), free(subposes), free(pix), free(vis);
    free(p_layout), free(p_true), free(p_bvh), free(p_rig), free(p_csv);
    return rc;
}

int poise_synth_run(const poise_scene *s, const char *dir, const poise_synth_options *opt_in,
                    poise_synth_report *rep, poise_error *err) {
    poise_synth_options opt;
    if (opt_in)
        opt = *opt_in;
    else
        poise_synth_options_default(&opt);
    poise_synth_report dummy;
    if (!rep) rep = &dummy;
    memset(rep, 0, sizeof *rep);
    if (s->rig.ncameras > 16) return poise_error_set(err, "at most 16 cameras");
    if (s->render.blur_subframes % 2 == 0)
        return poise_error_set(err,
                               "%s: render.blur_subframes must be odd (the centre sub-frame "
                               "is the frame's instant)",
                               s->path);
    int nframes = opt.frames > 0 ? opt.frames : poise_scene_frame_count(s);
    uint64_t seed = opt.use_seed ? opt.seed : s->seed;
    int nthreads = opt.threads < 1 ? 1 : opt.threads > 16 ? 16 : opt.threads;
    if (poise_synth_mkdirs(dir, err)) return -1;
    poise_render_options ro;
    synth_render_options(s, &ro);
    poise_renderer *rs[16] = {0};
    int rc = 0;
    for (int k = 0; k < nthreads && !rc; k++)
        rc = poise_renderer_create(&ro, &rs[k], err);
    if (!rc) rc = run_sequence(s, dir, nframes, seed, &opt, rs, nthreads, rep, err);
    int calib = opt.calibration < 0 ? s->calibration.enabled : opt.calibration;
    if (!rc && calib) rc = poise_synth_calibration(s, dir, seed, rs, nthreads, &opt, err);
    for (int k = 0; k < nthreads; k++)
        poise_renderer_destroy(rs[k]);
    return rc;
}
