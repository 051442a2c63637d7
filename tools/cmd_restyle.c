/* poise restyle: layer shape sets, balance shifts, reach and gaze onto a captured
 * clip (docs/restyle.md, docs/edit-files.md). */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <jansson.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "commands.h"
#include "poise/atomic_file.h"
#include "poise/bvh.h"
#include "poise/edit.h"
#include "poise/fit.h"
#include "poise/restyle.h"
#include "poise/rigmap.h"

static const char restyle_help[] =
    "usage: poise restyle IN.bvh [--set NAME --intensity X | --edit EDIT.json]\n"
    "                     [--object x,y,z] [--exaggerate K [--about neutral|mean]]\n"
    "                     -o OUT.bvh [--rig source|canonical] [--report R.json]\n"
    "       poise restyle --batch IN_DIR -o OUT_DIR [--jobs N] [same edit options]\n"
    "\n"
    "Restyles a captured clip: each frame's pose (the clip fitted to the canonical\n"
    "body, or used as it is when IN is already on the canonical rig) gets the\n"
    "offsets of a shape set at an intensity (spine, collars, pelvis, knees, arms),\n"
    "with the COM kept on the captured COM path plus the set's shift, the feet held\n"
    "where the capture put them and the support foot from contact detection; an\n"
    "edit file adds intensity curves, more layers, reach and gaze over frame\n"
    "ranges and balance shifts (docs/edit-files.md). The output has the input's\n"
    "frame count, rate and timing.\n"
    "\n"
    "options:\n"
    "  --set NAME         a built-in shape set (posture, beauty-line, recoil,\n"
    "                     strong-recoil, interest, interest-c) or a set .json file\n"
    "  --intensity X      its intensity, constant over the clip (required with --set)\n"
    "  --edit EDIT.json   an edit file (layers, curves, reach, gaze, balance)\n"
    "  --object x,y,z     the object the set reacts to (metres, world)\n"
    "  --exaggerate K     scale the performer's own stance parameters by K about\n"
    "                     the reference (K > 1 exaggerates, K < 1 calms)\n"
    "  --about REF        neutral (the canonical neutral stance, default) or mean\n"
    "                     (the clip's mean stance)\n"
    "  -o, --output OUT   output BVH (a directory with --batch); written to a\n"
    "                     temporary file and renamed, never half-written\n"
    "  --rig RIG          source (default): the input's own rig, with the edit\n"
    "                     transferred onto the joints it changed (every other\n"
    "                     channel keeps the source's value); canonical: our rig\n"
    "  --report R.json    machine-readable report (with --batch: the summary)\n"
    "  --batch IN_DIR     restyle every .bvh in IN_DIR into OUT_DIR; a clip that\n"
    "                     fails is reported and the others go on\n"
    "  --jobs N           clips restyled in parallel with --batch (default 2)\n"
    "  --solve-all        solve frames the edit leaves untouched too (testing)\n"
    "  -h, --help         this text\n"
    "\n"
    "Prints one line per clip: frames, contacts, foot slide, COM error, pops, time.\n"
    "Exit status 0 on success; on failure one line 'poise: error: ...' on stderr.\n";

typedef struct restyle_args {
    const char *in, *out, *set, *edit, *report, *batch, *about;
    int has_intensity, has_object, rig_canonical, jobs, solve_all, has_exaggerate;
    double intensity, object[3], exaggerate;
} restyle_args;

/* Source-joint tracks for edit files naming a joint of the clip. */
typedef struct track_table {
    const poise_clip *clip;
    int n;
    char *name[32];
    poise_vec3 *pts[32];
} track_table;

static int track_lookup(void *user, const char *name, const poise_vec3 **track) {
    track_table *t = user;
    for (int i = 0; i < t->n; i++)
        if (!strcmp(t->name[i], name)) return *track = t->pts[i], 0;
    int j = poise_clip_find_joint(t->clip, name);
    if (j < 0 || t->n == 32) return -1;
    poise_vec3 *p = malloc(sizeof *p * (size_t)(t->clip->nframes ? t->clip->nframes : 1));
    poise_xform *w = malloc(sizeof *w * (size_t)t->clip->njoints);
    char *nm = strdup(name);
    if (!p || !w || !nm) {
        free(p), free(w), free(nm);
        return -1;
    }
    for (int f = 0; f < t->clip->nframes; f++) {
        poise_clip_world(t->clip, f, w);
        p[f] = w[j].pos;
    }
    free(w);
    t->name[t->n] = nm, t->pts[t->n] = p, t->n++;
    *track = p;
    return 0;
}

static void track_free(track_table *t) {
    for (int i = 0; i < t->n; i++)
        free(t->name[i]), free(t->pts[i]);
    t->n = 0;
}

/* What one clip's restyle produced (for the line, the report and the batch). */
typedef struct clip_outcome {
    int ok;
    char error[POISE_ERROR_MAX];
    int frames, fitted, phases;
    double fps, fit_s, total_s, fit_error_mm;
    poise_restyle_result r;
} clip_outcome;

static json_t *outcome_json(const char *in, const char *out, const clip_outcome *o) {
    json_t *j = json_object();
    json_object_set_new(j, "input", json_string(in));
    if (out) json_object_set_new(j, "output", json_string(out));
    if (!o->ok) {
        json_object_set_new(j, "error", json_string(o->error));
        return j;
    }
    const poise_restyle_result *r = &o->r;
    json_object_set_new(j, "frames", json_integer(o->frames));
    json_object_set_new(j, "fps", json_real(o->fps));
    json_object_set_new(j, "foot_slide_max_mm", json_real(r->foot_slide_max_mm));
    json_object_set_new(j, "foot_slide_source_max_mm", json_real(r->foot_slide_source_max_mm));
    json_object_set_new(j, "com_error_max_m", json_real(r->com_error_max_m));
    json_object_set_new(j, "reach_error_max_m", json_real(r->reach_error_max_m));
    json_object_set_new(j, "gaze_error_max_deg", json_real(r->gaze_error_max_deg));
    json_object_set_new(j, "pops", json_integer(r->pops));
    json_object_set_new(j, "source_pops", json_integer(r->source_pops));
    json_object_set_new(j, "accel_ratio_max", json_real(r->accel_ratio_max));
    json_object_set_new(j, "time_s", json_real(o->total_s));
    json_object_set_new(j, "restyle_time_s", json_real(r->time_s));
    json_object_set_new(j, "fit_time_s", json_real(o->fit_s));
    json_object_set_new(j, "fitted", json_boolean(o->fitted));
    if (o->fitted) json_object_set_new(j, "fit_error_median_mm", json_real(o->fit_error_mm));
    json_object_set_new(j, "contact_phases", json_integer(o->phases));
    json_object_set_new(j, "frames_solved", json_integer(r->frames_solved));
    json_object_set_new(j, "balance_failures", json_integer(r->balance_failures));
    json_object_set_new(j, "balance_evals_mean", json_real(r->balance_evals_mean));
    json_object_set_new(j, "reach_frames", json_integer(r->reach_frames));
    json_object_set_new(j, "reach_evals_mean", json_real(r->reach_evals_mean));
    if (r->has_readback) {
        json_t *rb = json_object();
        json_object_set_new(rb, "residual_rms_deg", json_real(r->readback.residual_rms_deg));
        json_object_set_new(rb, "residual_max_deg", json_real(r->readback.residual_max_deg));
        json_object_set_new(rb, "explained", json_real(r->readback.explained));
        json_object_set_new(rb, "lower_body_error_mm", json_real(r->readback.lower_body_error_mm));
        json_object_set_new(rb, "sagittal_class",
                            json_string(poise_spine_class_name(r->readback.sagittal_class)));
        json_object_set_new(rb, "coronal_class",
                            json_string(poise_spine_class_name(r->readback.coronal_class)));
        json_object_set_new(j, "readback", rb);
    }
    return j;
}

static int write_json(const char *path, json_t *j, poise_error *err) {
    char *text = json_dumps(j, JSON_INDENT(2) | JSON_REAL_PRECISION(10));
    if (!text) return poise_error_set(err, "%s: out of memory", path);
    size_t len = strlen(text);
    char *t2 = realloc(text, len + 2);
    if (t2) text = t2, text[len++] = '\n', text[len] = 0;
    int rc = poise_atomic_write(path, text, len, err);
    free(text);
    return rc;
}

static const char *dir_of(const char *path, char *buf, size_t n) {
    snprintf(buf, n, "%s", path);
    char *s = strrchr(buf, '/');
    if (!s) return NULL;
    *s = 0;
    return buf;
}

/* Restyles one clip IN -> OUT; fit_threads for the clip fit. */
static void restyle_one(const restyle_args *a, const char *in, const char *out, int fit_threads,
                        clip_outcome *o) {
    memset(o, 0, sizeof *o);
    double t0 = cli_now_s();
    poise_error err;
    poise_error_clear(&err);
    poise_clip clip;
    poise_clip_init(&clip);
    poise_body body;
    poise_pose *poses = NULL, *alloc_poses = NULL;
    poise_fit_clip_result fit;
    memset(&fit, 0, sizeof fit);
    int map[POISE_RIGMAP_TARGET_COUNT];
    track_table tracks = {0};
    poise_edit *edit = malloc(sizeof *edit);
    poise_clip outclip;
    poise_clip_init(&outclip);
    if (!edit) {
        snprintf(o->error, sizeof o->error, "out of memory");
        return;
    }
    if (poise_bvh_read(in, NULL, &clip, &err)) goto fail;
    if (clip.nframes < 1) {
        poise_error_set(&err, "%s: the clip has no frames", in);
        goto fail;
    }
    if (poise_restyle_canonical_map(&clip, map)) {
        alloc_poses = malloc(sizeof *alloc_poses * (size_t)clip.nframes);
        if (!alloc_poses) {
            poise_error_set(&err, "out of memory");
            goto fail;
        }
        if (poise_restyle_canonical_read(&clip, map, &body, alloc_poses, &err)) goto fail;
        poses = alloc_poses;
    } else {
        poise_rigmap rm;
        if (poise_rigmap_guess(&clip, &rm) < 6) {
            poise_error_set(&err, "%s: cannot map this rig onto the canonical body", in);
            goto fail;
        }
        poise_fit_clip_options fo;
        poise_fit_clip_options_default(&fo);
        fo.threads = fit_threads;
        if (poise_fit_clip(&clip, &rm, &fo, &fit, &err)) {
            poise_error_prefix(&err, "%s: fit", in);
            goto fail;
        }
        body = fit.body;
        poses = fit.poses;
        o->fitted = 1;
        o->fit_s = fit.time_s;
        o->fit_error_mm = fit.error_median_mm;
        for (int j = 0; j < POISE_JOINT_COUNT; j++)
            map[j] = rm.source[j];
    }

    /* The edit: a file, or the one-layer flags. */
    tracks.clip = &clip;
    if (a->edit) {
        char dbuf[4096];
        poise_edit_context ctx = {clip.frame_time, track_lookup, &tracks,
                                  dir_of(a->edit, dbuf, sizeof dbuf)};
        if (poise_edit_load(a->edit, &ctx, edit, &err)) goto fail;
    } else
        poise_edit_init(edit);
    if (a->set) {
        if (edit->nlayers == POISE_EDIT_MAX_LAYERS) {
            poise_error_set(&err, "too many layers");
            goto fail;
        }
        poise_layer *L = &edit->layer[edit->nlayers];
        memset(L, 0, sizeof *L);
        L->kind = POISE_LAYER_SET;
        if (poise_edit_load_set(a->set, NULL, &L->set, &err)) goto fail;
        if (a->intensity < L->set.min_intensity || a->intensity > L->set.max_intensity) {
            poise_error_set(&err, "--intensity %g outside the range [%g, %g] of set '%s'",
                            a->intensity, L->set.min_intensity, L->set.max_intensity, L->set.name);
            goto fail;
        }
        poise_curve_constant(&L->intensity, a->intensity);
        if (a->has_object) {
            L->has_object = 1;
            L->object.kind = POISE_POINT_FIXED;
            L->object.fixed = poise_v3(a->object[0], a->object[1], a->object[2]);
        }
        edit->nlayers++;
    }
    if (a->has_exaggerate) {
        edit->exaggerate = a->exaggerate;
        edit->about_mean = a->about && !strcmp(a->about, "mean");
    }

    poise_restyle_options ro;
    poise_restyle_options_default(&ro);
    ro.force_solve = a->solve_all;
    if (poise_restyle(&body, poses, clip.nframes, clip.frame_time, edit, &ro, &o->r, &err))
        goto fail;

    if (a->rig_canonical && o->fitted) {
        if (poise_restyle_canonical_clip(&body, o->r.poses, clip.nframes, clip.frame_time, &outclip,
                                         &err))
            goto fail;
    } else if (poise_restyle_transfer(&clip, map, &body, poses, o->r.poses, clip.nframes, &outclip,
                                      &err))
        goto fail;
    if (poise_bvh_write(out, &outclip, NULL, &err)) goto fail;

    o->ok = 1;
    o->frames = clip.nframes;
    o->fps = 1.0 / clip.frame_time;
    o->phases = o->r.contacts.nphases;
    o->total_s = cli_now_s() - t0;
    goto done;
fail:
    o->ok = 0;
    snprintf(o->error, sizeof o->error, "%s", err.message);
    poise_restyle_result_free(&o->r);
done:
    track_free(&tracks);
    free(edit);
    free(alloc_poses);
    poise_fit_clip_result_free(&fit);
    poise_clip_free(&outclip);
    poise_clip_free(&clip);
}

static void print_line(FILE *fp, const char *in, const char *out, const clip_outcome *o) {
    const poise_restyle_result *r = &o->r;
    fprintf(fp,
            "%s -> %s: %d frames, %g fps, %d contact phases, foot slide %.3f mm (source %.1f), "
            "COM error %.2g m, pops %d, %.2f s\n",
            in, out, o->frames, o->fps, o->phases, r->foot_slide_max_mm,
            r->foot_slide_source_max_mm, r->com_error_max_m, r->pops, o->total_s);
}

/* ---- batch ---- */

typedef struct batch {
    const restyle_args *a;
    char **in, **out;
    clip_outcome *res;
    int n, next, done;
    pthread_mutex_t lock;
    int tty;
} batch;

static void *batch_worker(void *arg) {
    batch *b = arg;
    for (;;) {
        pthread_mutex_lock(&b->lock);
        int i = b->next < b->n ? b->next++ : -1;
        pthread_mutex_unlock(&b->lock);
        if (i < 0) return NULL;
        restyle_one(b->a, b->in[i], b->out[i], 1, &b->res[i]);
        pthread_mutex_lock(&b->lock);
        b->done++;
        if (b->tty)
            fprintf(stderr, "\r[%d/%d] %s%s", b->done, b->n, b->in[i],
                    b->res[i].ok ? "" : " (failed)");
        pthread_mutex_unlock(&b->lock);
    }
}

static int cmp_str(const void *x, const void *y) {
    return strcmp(*(char *const *)x, *(char *const *)y);
}

static int run_batch(const restyle_args *a) {
    DIR *d = opendir(a->batch);
    if (!d) return cli_fail("--batch: cannot open directory '%s'", a->batch);
    struct stat st;
    if (stat(a->out, &st) || !S_ISDIR(st.st_mode)) {
        closedir(d);
        return cli_fail("-o: '%s' is not a directory (create it first)", a->out);
    }
    batch b;
    memset(&b, 0, sizeof b);
    b.a = a;
    int cap = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        size_t l = strlen(e->d_name);
        if (l < 5 || strcmp(e->d_name + l - 4, ".bvh")) continue;
        if (b.n == cap) {
            cap = cap ? 2 * cap : 16;
            char **ni = realloc(b.in, sizeof *ni * (size_t)cap);
            if (!ni) break;
            b.in = ni;
        }
        b.in[b.n++] = strdup(e->d_name);
    }
    closedir(d);
    qsort(b.in, (size_t)b.n, sizeof *b.in, cmp_str);
    b.out = calloc((size_t)(b.n ? b.n : 1), sizeof *b.out);
    b.res = calloc((size_t)(b.n ? b.n : 1), sizeof *b.res);
    if (!b.out || !b.res) return cli_fail("out of memory");
    for (int i = 0; i < b.n; i++) {
        char *name = b.in[i];
        size_t li = strlen(a->batch) + strlen(name) + 2, lo = strlen(a->out) + strlen(name) + 2;
        b.in[i] = malloc(li);
        b.out[i] = malloc(lo);
        snprintf(b.in[i], li, "%s/%s", a->batch, name);
        snprintf(b.out[i], lo, "%s/%s", a->out, name);
        free(name);
    }
    b.tty = isatty(2);
    pthread_mutex_init(&b.lock, NULL);
    double t0 = cli_now_s();
    int jobs = a->jobs > 0 ? a->jobs : 2;
    if (jobs > b.n) jobs = b.n > 0 ? b.n : 1;
    pthread_t th[64];
    int started = 0;
    for (int k = 0; k < jobs && k < 64; k++)
        if (!pthread_create(&th[k], NULL, batch_worker, &b)) started++;
    if (!started) batch_worker(&b);
    for (int k = 0; k < started; k++)
        pthread_join(th[k], NULL);
    pthread_mutex_destroy(&b.lock);
    if (b.tty) fputc('\n', stderr);
    int failed = 0;
    long frames = 0;
    json_t *clips = json_array();
    for (int i = 0; i < b.n; i++) {
        if (b.res[i].ok) {
            print_line(stdout, b.in[i], b.out[i], &b.res[i]);
            frames += b.res[i].frames;
        } else {
            failed++;
            fprintf(stderr, "poise: error: %s\n", b.res[i].error);
        }
        json_array_append_new(clips, outcome_json(b.in[i], b.out[i], &b.res[i]));
    }
    double wall = cli_now_s() - t0;
    printf("batch: %d clips, %d restyled, %d failed, %ld frames, %.2f s (%d jobs)\n", b.n,
           b.n - failed, failed, frames, wall, jobs);
    int rc = failed ? 1 : 0;
    if (a->report) {
        json_t *j = json_object();
        json_object_set_new(j, "clips", json_integer(b.n));
        json_object_set_new(j, "restyled", json_integer(b.n - failed));
        json_object_set_new(j, "failed", json_integer(failed));
        json_object_set_new(j, "frames", json_integer(frames));
        json_object_set_new(j, "jobs", json_integer(jobs));
        json_object_set_new(j, "time_s", json_real(wall));
        json_object_set_new(j, "results", clips);
        poise_error err;
        if (write_json(a->report, j, &err)) rc = cli_fail_err(&err);
        json_decref(j);
    } else
        json_decref(clips);
    for (int i = 0; i < b.n; i++) {
        free(b.in[i]), free(b.out[i]);
        poise_restyle_result_free(&b.res[i].r);
    }
    free(b.in), free(b.out), free(b.res);
    return rc;
}

int cmd_restyle(int argc, char **argv) {
    restyle_args a;
    memset(&a, 0, sizeof a);
    a.jobs = 2;
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
#define NEED_VALUE                                                                                 \
    do {                                                                                           \
        if (!v) return cli_fail("%s needs a value (poise restyle --help)", s);                     \
        i++;                                                                                       \
    } while (0)
        if (cli_is_help(s)) {
            fputs(restyle_help, stdout);
            return 0;
        } else if (!strcmp(s, "-o") || !strcmp(s, "--output")) {
            NEED_VALUE;
            a.out = v;
        } else if (!strcmp(s, "--set")) {
            NEED_VALUE;
            a.set = v;
        } else if (!strcmp(s, "--intensity")) {
            NEED_VALUE;
            if (cli_parse_double(s, v, &a.intensity)) return 1;
            a.has_intensity = 1;
        } else if (!strcmp(s, "--edit")) {
            NEED_VALUE;
            a.edit = v;
        } else if (!strcmp(s, "--object")) {
            NEED_VALUE;
            if (cli_parse_vec3(s, v, a.object)) return 1;
            a.has_object = 1;
        } else if (!strcmp(s, "--rig")) {
            NEED_VALUE;
            if (!strcmp(v, "canonical"))
                a.rig_canonical = 1;
            else if (strcmp(v, "source"))
                return cli_fail("--rig must be source or canonical, not '%s'", v);
        } else if (!strcmp(s, "--report")) {
            NEED_VALUE;
            a.report = v;
        } else if (!strcmp(s, "--exaggerate")) {
            NEED_VALUE;
            if (cli_parse_double(s, v, &a.exaggerate)) return 1;
            if (!(a.exaggerate > -5 && a.exaggerate < 5))
                return cli_fail("--exaggerate %g: expected a factor in (-5, 5)", a.exaggerate);
            a.has_exaggerate = 1;
        } else if (!strcmp(s, "--about")) {
            NEED_VALUE;
            if (strcmp(v, "neutral") && strcmp(v, "mean"))
                return cli_fail("--about must be neutral or mean, not '%s'", v);
            a.about = v;
        } else if (!strcmp(s, "--batch")) {
            NEED_VALUE;
            a.batch = v;
        } else if (!strcmp(s, "--jobs")) {
            NEED_VALUE;
            long j;
            if (cli_parse_int(s, v, 1, 64, &j)) return 1;
            a.jobs = (int)j;
        } else if (!strcmp(s, "--solve-all")) {
            a.solve_all = 1;
        } else if (s[0] == '-' && s[1]) {
            return cli_fail("unknown option '%s' (poise restyle --help)", s);
        } else if (!a.in) {
            a.in = s;
        } else
            return cli_fail("unexpected argument '%s' (one input clip)", s);
#undef NEED_VALUE
    }
    if (!a.out) return cli_fail("-o OUT is required (poise restyle --help)");
    if (a.batch && a.in) return cli_fail("give either IN.bvh or --batch IN_DIR, not both");
    if (!a.batch && !a.in) return cli_fail("no input clip (poise restyle --help)");
    if (a.set && !a.has_intensity) return cli_fail("--set needs --intensity X");
    if (a.has_intensity && !a.set) return cli_fail("--intensity needs --set NAME");
    if (a.has_object && !a.set) return cli_fail("--object needs --set NAME");
    if (a.about && !a.has_exaggerate) return cli_fail("--about needs --exaggerate K");
    if (!a.set && !a.edit && !a.has_exaggerate)
        return cli_fail("nothing to do: give --set, --edit or --exaggerate");
    if (a.set) {
        poise_shape_set set;
        poise_error err;
        if (poise_edit_load_set(a.set, NULL, &set, &err)) return cli_fail_err(&err);
    }
    if (a.batch) return run_batch(&a);

    clip_outcome o;
    restyle_one(&a, a.in, a.out, 2, &o);
    if (!o.ok) return cli_fail("%s", o.error);
    print_line(stdout, a.in, a.out, &o);
    int rc = 0;
    if (a.report) {
        json_t *j = outcome_json(a.in, a.out, &o);
        poise_error err;
        if (write_json(a.report, j, &err)) rc = cli_fail_err(&err);
        json_decref(j);
    }
    poise_restyle_result_free(&o.r);
    return rc;
}
