/* poise synth, end to end on a short studio4 sequence (calibration off):
 * 1. every output is written;
 * 2. determinism: a second run gives byte-identical files (MJPG videos included);
 * 3. truth_corners.csv agrees with rig.json + placements_true.json + truth.bvh
 *    re-projected (within 1e-6 px);
 * 4. rendered tags are real tags: the AprilTag detector on the decoded videos finds
 *    >= 98% of the tags with projected side >= 40 px and visible >= 0.9, median
 *    corner error <= 0.3 px (AprilTag 3.3 corners - 0.5 = OpenCV pixel centres). */
#define _POSIX_C_SOURCE 200809L
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "poise/canonical_bvh.h"
#include "check.h"
#include "layout.h"
#include "poise/bvh.h"
#include "poise/rig.h"
#include "poise/video.h"
#include "render.h"
#include "scene.h"
#include "synth.h"

#define FRAMES 15

typedef struct truth_row {
    int frame, camera, id;
    double c[4][2], side, visible;
} truth_row;

static int read_truth(const char *path, truth_row **rows) {
    FILE *fp = fopen(path, "r");
    if (!fp) return -1;
    int n = 0, cap = 1024;
    *rows = malloc(sizeof **rows * (size_t)cap);
    char line[1024];
    while (fgets(line, sizeof line, fp)) {
        if (line[0] == '#' || line[0] == 'f') continue;
        if (n == cap) *rows = realloc(*rows, sizeof **rows * (size_t)(cap *= 2));
        truth_row *r = &(*rows)[n];
        if (sscanf(line, "%d,%d,%d,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &r->frame, &r->camera,
                   &r->id, &r->c[0][0], &r->c[0][1], &r->c[1][0], &r->c[1][1], &r->c[2][0],
                   &r->c[2][1], &r->c[3][0], &r->c[3][1], &r->side, &r->visible) == 13)
            n++;
    }
    fclose(fp);
    return n;
}

/* dir + "/" + name into buf (truncated to n - 1 characters). */
static const char *cat(char *buf, size_t n, const char *dir, const char *name) {
    size_t a = strlen(dir), b = strlen(name);
    if (a > n - 2) a = n - 2;
    if (b > n - 2 - a) b = n - 2 - a;
    memcpy(buf, dir, a);
    buf[a] = '/';
    memcpy(buf + a + 1, name, b);
    buf[a + 1 + b] = '\0';
    return buf;
}

static char *slurp(const char *path, size_t *len) {
    FILE *fp = fopen(path, "rb");
    if (!fp) return NULL;
    fseek(fp, 0, SEEK_END);
    long n = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    char *buf = malloc((size_t)n + 1);
    *len = fread(buf, 1, (size_t)n, fp);
    fclose(fp);
    return buf;
}

static void check_same_file(const char *a, const char *b, const char *name) {
    char pa[1024], pb[1024];
    cat(pa, sizeof pa, a, name);
    cat(pb, sizeof pb, b, name);
    size_t la = 0, lb = 0;
    char *x = slurp(pa, &la), *y = slurp(pb, &lb);
    CHECK(x && y, "%s missing", name);
    if (x && y) {
        CHECK(la == lb && memcmp(x, y, la) == 0, "%s differs between two runs (%zu vs %zu bytes)",
              name, la, lb);
        CHECK(la > 0, "%s is empty", name);
        check_note("determinism: %s identical (%zu bytes)", name, la);
    }
    free(x), free(y);
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Re-projects every truth row from the written files. */
static void check_consistency(const char *dir, const truth_row *rows, int nrows) {
    char p[1024];
    poise_error err;
    poise_rig rig;
    cat(p, sizeof p, dir, "rig.json");
    int rc = poise_rig_load(p, &rig, &err);
    CHECK(rc == 0, "rig: %s", err.message);
    poise_layout lay;
    cat(p, sizeof p, dir, "placements_true.json");
    int rc2 = poise_layout_load(p, &lay, &err);
    CHECK(rc2 == 0, "placements: %s", err.message);
    poise_clip clip;
    cat(p, sizeof p, dir, "truth.bvh");
    int rc3 = poise_bvh_read(p, NULL, &clip, &err);
    CHECK(rc3 == 0, "truth.bvh: %s", err.message);
    if (rc || rc2 || rc3) return;
    CHECK(clip.nframes == FRAMES, "truth.bvh has %d frames", clip.nframes);
    poise_body body;
    poise_pose *poses = calloc((size_t)clip.nframes, sizeof *poses);
    CHECK(poise_canonical_body(&clip, &body, &err) == 0, "%s", err.message);
    CHECK(poise_canonical_poses(&clip, poses, &err) == 0, "%s", err.message);
    CHECK(nrows == FRAMES * rig.ncameras * lay.ntags, "%d rows, expected %d", nrows,
          FRAMES * rig.ncameras * lay.ntags);
    double worst = 0;
    for (int i = 0; i < nrows; i++) {
        const truth_row *r = &rows[i];
        int t = poise_layout_find(&lay, r->id);
        if (t < 0 || r->frame >= clip.nframes || r->camera >= rig.ncameras) {
            CHECK(0, "row %d: unknown tag %d / frame %d / camera %d", i, r->id, r->frame,
                  r->camera);
            continue;
        }
        poise_fk fk;
        poise_fk_compute(&body, &poses[r->frame], &fk);
        poise_render_tag tag = {r->id, lay.tags[t].joint, lay.tags[t].pose, lay.tags[t].size, 0};
        double px[4][2];
        poise_tag_corners_px(&rig.cameras[r->camera], &tag, &fk, px);
        for (int k = 0; k < 4; k++)
            for (int a = 0; a < 2; a++)
                if (fabs(px[k][a] - r->c[k][a]) > worst) worst = fabs(px[k][a] - r->c[k][a]);
    }
    check_note("truth_corners.csv vs re-projection of rig.json + placements_true.json + "
               "truth.bvh: max difference %.2e px over %d rows",
               worst, nrows);
    CHECK_NEAR(worst, 0.0, 1e-6, "truth corner re-projection (px)");
    free(poses);
    poise_clip_free(&clip);
    poise_layout_free(&lay);
    poise_rig_free(&rig);
}

/* Detector on the decoded videos vs truth. */
static void check_detection(const char *dir, const poise_scene *scene, const truth_row *rows,
                            int nrows) {
    apriltag_family_t *fam = tag36h11_create();
    apriltag_detector_t *td = apriltag_detector_create();
    apriltag_detector_add_family(td, fam);
    td->nthreads = 2;
    int eligible = 0, found = 0, nerr = 0;
    double *errs = malloc(sizeof(double) * (size_t)nrows * 4);
    for (int c = 0; c < scene->rig.ncameras; c++) {
        char p[1024];
        char name[POISE_CAMERA_NAME_MAX + 8];
        snprintf(name, sizeof name, "%s.avi", scene->rig.cameras[c].name);
        cat(p, sizeof p, dir, name);
        poise_video_reader *vr;
        poise_error err;
        if (poise_video_reader_open(p, &vr, &err)) {
            CHECK(0, "%s", err.message);
            continue;
        }
        poise_image img = {0};
        for (int f = 0; poise_video_reader_read_gray(vr, &img, &err) == 1; f++) {
            image_u8_t im = {
                .width = img.width, .height = img.height, .stride = img.stride, .buf = img.data};
            zarray_t *dets = apriltag_detector_detect(td, &im);
            for (int i = 0; i < nrows; i++) {
                const truth_row *r = &rows[i];
                if (r->frame != f || r->camera != c || r->side < 40 || r->visible < 0.9) continue;
                eligible++;
                for (int d = 0; d < zarray_size(dets); d++) {
                    apriltag_detection_t *det;
                    zarray_get(dets, d, &det);
                    if (det->id != r->id) continue;
                    found++;
                    for (int k = 0; k < 4; k++)
                        errs[nerr++] =
                            hypot(det->p[k][0] - 0.5 - r->c[k][0], det->p[k][1] - 0.5 - r->c[k][1]);
                    break;
                }
            }
            apriltag_detections_destroy(dets);
        }
        poise_image_free(&img);
        poise_video_reader_close(vr);
    }
    double recall = eligible ? (double)found / eligible : 0;
    qsort(errs, (size_t)nerr, sizeof *errs, cmp_double);
    double median = nerr ? errs[nerr / 2] : INFINITY;
    check_note("detection through MJPG: %d of %d tags (side >= 40 px, visible >= 0.9) found, "
               "recall %.1f%%; median corner error %.3f px, 90th percentile %.3f px",
               found, eligible, 100 * recall, median, nerr ? errs[nerr * 9 / 10] : INFINITY);
    CHECK(eligible >= 20, "only %d eligible tags: the test would prove little", eligible);
    CHECK(recall >= 0.98, "recall %.3f < 0.98", recall);
    CHECK(median <= 0.3, "median corner error %.3f px > 0.3", median);
    free(errs);
    apriltag_detector_destroy(td);
    tag36h11_destroy(fam);
}

int main(void) {
    const char *src = check_env("POISE_SOURCE_DIR"), *tmp = check_env("POISE_TMP");
    char scene_path[1024], a[1024], b[1024];
    cat(scene_path, sizeof scene_path, src, "data-synthetic/scenes/studio4.json");
    cat(a, sizeof a, tmp, "synth_a");
    cat(b, sizeof b, tmp, "synth_b");
    poise_scene scene;
    poise_error err;
    int rc = poise_scene_load(scene_path, &scene, &err);
    CHECK(rc == 0, "%s", err.message);
    if (rc) return check_done();
    poise_synth_options opt;
    poise_synth_options_default(&opt);
    opt.frames = FRAMES;
    opt.calibration = 0;
    poise_synth_report rep;
    rc = poise_synth_run(&scene, a, &opt, &rep, &err);
    CHECK(rc == 0, "run 1: %s", err.message);
    check_note("studio4: %d cameras x %d frames, %d tags, %.1f camera-frames/s", rep.cameras,
               rep.frames, rep.tags, rep.camera_frames / rep.render_seconds);
    opt.threads = 1; /* the thread count must not change a byte */
    int rc2 = poise_synth_run(&scene, b, &opt, &rep, &err);
    CHECK(rc2 == 0, "run 2: %s", err.message);
    if (rc || rc2) return check_done();
    const char *files[] = {"rig.json",  "layout.json",       "placements_true.json",
                           "truth.bvh", "truth_corners.csv", "cam0.avi",
                           "cam1.avi",  "cam2.avi",          "cam3.avi"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++)
        check_same_file(a, b, files[i]);

    char p[1024];
    cat(p, sizeof p, a, "truth_corners.csv");
    truth_row *rows = NULL;
    int nrows = read_truth(p, &rows);
    CHECK(nrows > 0, "no rows in %s", p);
    int occluded = 0;
    for (int i = 0; i < nrows; i++)
        occluded += rows[i].visible == 0.0;
    check_note("%d truth rows, %d with visible = 0 (occluded, facing away or outside)", nrows,
               occluded);
    CHECK(occluded > 0 && occluded < nrows, "visible is 0 for %d of %d rows", occluded, nrows);
    check_consistency(a, rows, nrows);
    check_detection(a, &scene, rows, nrows);
    free(rows);
    poise_scene_free(&scene);
    return check_done();
}
