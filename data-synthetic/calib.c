/* Calibration sequences: an AprilTag grid board moved through each camera's view,
 * and a floor board seen by every camera (see calib.h). */
#define _POSIX_C_SOURCE 200809L
#include "calib.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "poise/atomic_file.h"
#include "poise/board.h"
#include "poise/image.h"
#include "poise/video.h"
#include "synth_internal.h"

/* Height of the floor board's printed face above the floor (m): a board on 5 mm foam.
 * At 1 mm the floor's checker showed through the board's white margins (depth
 * interpolation over the 50 m floor triangles), and only 10-13 of its 48 tags were
 * detected from studio4's cameras; at 5 mm, 36-39. */
#define FLOOR_BOARD_HEIGHT 0.005

static char *join(const char *dir, const char *name) {
    size_t n = strlen(dir) + strlen(name) + 2;
    char *s = malloc(n);
    if (s) snprintf(s, n, "%s/%s", dir, name);
    return s;
}

static int load_board(const char *path, int rows, int cols, double size, double spacing,
                      int first_id, poise_board *b, poise_error *err) {
    if (path) return poise_board_load(path, b, err);
    if (poise_board_make_grid(b, "tag36h11", rows, cols, size, spacing, err)) return -1;
    b->first_id = first_id;
    return poise_board_validate(b, err);
}

/* Pattern extent (outer corners of the black squares), board frame. */
static void board_extent(const poise_board *b, double *w, double *h) {
    *w = b->cols * b->tag_size + (b->cols - 1) * b->tag_spacing;
    *h = b->rows * b->tag_size + (b->rows - 1) * b->tag_spacing;
}

/* World-fixed render tags of a board at pose (board frame -> world). */
static int board_tags(const poise_board *b, poise_xform pose, poise_render_tag *out) {
    int n = poise_board_tag_count(b);
    for (int i = 0; i < n; i++) {
        poise_vec3 c[4];
        poise_board_tag_corners(b, b->first_id + i, c);
        poise_vec3 centre =
            poise_v3_scale(poise_v3_add(poise_v3_add(c[0], c[1]), poise_v3_add(c[2], c[3])), 0.25);
        poise_xform local = {poise_quat_identity(), centre};
        out[i].id = b->first_id + i;
        out[i].joint = -1;
        out[i].pose = poise_xform_mul(pose, local);
        out[i].size = b->tag_size;
        out[i].backing = 0.5 * b->tag_spacing; /* neighbouring backings tile the board */
    }
    return n;
}

static poise_xform camera_to_world(const poise_camera *cam) {
    poise_xform w2c = {poise_mat3_to_quat(cam->R), cam->t};
    return poise_xform_inverse(w2c);
}

/* The sweep's design: SWEEP_POSITIONS board centres on a 5 x 3 grid of the image
 * (the board reaching the image corners and edges), each at SWEEP_TILTS orientations
 * (facing the camera; 45 deg up, down, left, right) and SWEEP_DISTANCES distances:
 * SWEEP_POSES poses in all. Every image region sees opposite tilts alike, so a
 * detector bias that depends on the tilt's sign cancels instead of turning into a
 * focal-length or distortion error (a Lissajous sweep, where position and tilt move
 * together, left studio4's focal lengths 0.03-0.05 % off with 150 views). */
#define SWEEP_COLS 5
#define SWEEP_ROWS 3
#define SWEEP_POSITIONS (SWEEP_COLS * SWEEP_ROWS)
#define SWEEP_TILTS 5
#define SWEEP_DISTANCES 2
#define SWEEP_POSES (SWEEP_POSITIONS * SWEEP_TILTS * SWEEP_DISTANCES)
#define SWEEP_TILT_DEG 45.0

/* Board pose (board -> world) for frame i of n of camera cam's sweep: pose k of the
 * design (all of them when n >= SWEEP_POSES, evenly thinned otherwise), positions
 * visited row by row in a snake (the board moves across the view at one tilt and
 * distance, then the next). Repeats (n > SWEEP_POSES) shift the grid by a third of a
 * cell and turn the board in its plane. */
static poise_xform sweep_pose(const poise_camera *cam, const poise_board *b, int i, int n) {
    double W, H;
    board_extent(b, &W, &H);
    int k = n >= SWEEP_POSES ? i % SWEEP_POSES : (int)((long)i * SWEEP_POSES / n);
    int pass = n >= SWEEP_POSES ? i / SWEEP_POSES : 0;
    int p = k % SWEEP_POSITIONS, tilt = (k / SWEEP_POSITIONS) % SWEEP_TILTS;
    int far = (k / (SWEEP_POSITIONS * SWEEP_TILTS)) % SWEEP_DISTANCES;
    int row = p / SWEEP_COLS, col = p % SWEEP_COLS;
    if (row % 2) col = SWEEP_COLS - 1 - col;
    double shift = (pass % 3) / 3.0 - 1.0 / 3.0; /* -1/3, 0, +1/3 of a cell */
    /* board centre in half-image units: edges of the board reach the image's edges */
    double u = 0.62 * ((col + (pass ? shift : 0)) / (SWEEP_COLS - 1) * 2 - 1);
    double v = 0.58 * ((row + (pass ? shift : 0)) / (SWEEP_ROWS - 1) * 2 - 1);
    /* distance: the board spans 40 % of the image width at z0 */
    double z0 = cam->fx * W / (0.4 * cam->width);
    double z = z0 * (far ? 1.15 : 0.75);
    static const double tilts[SWEEP_TILTS][2] = {{0, 0}, {1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    double alpha = SWEEP_TILT_DEG * POISE_DEG * tilts[tilt][0];
    double beta = SWEEP_TILT_DEG * POISE_DEG * tilts[tilt][1];
    /* a little in-plane turn, varying with the position (edges not all aligned with
     * the pixel grid), more on repeats */
    double gamma = POISE_DEG * (8.0 * ((p * 7 + tilt) % 5 - 2) + 25.0 * pass);
    poise_vec3 centre = {u * z * 0.5 * cam->width / cam->fx, v * z * 0.5 * cam->height / cam->fy,
                         z};
    poise_quat q =
        poise_quat_mul(poise_quat_mul(poise_quat_about(0, alpha), poise_quat_about(1, beta)),
                       poise_quat_about(2, gamma));
    poise_vec3 cb = {0.5 * W, 0.5 * H, 0};
    poise_xform b2c = {q, poise_v3_sub(centre, poise_quat_rotate(q, cb))};
    return poise_xform_mul(camera_to_world(cam), b2c);
}

static int write_floor_pose(const char *path, poise_xform pose, poise_error *err) {
    poise_mat3 R = poise_quat_to_mat3(pose.rot);
    char text[1024];
    int n = snprintf(text, sizeof text,
                     "{\n  \"R\": [%.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g, "
                     "%.17g],\n  \"t\": [%.17g, %.17g, %.17g]\n}\n",
                     R.m[0], R.m[1], R.m[2], R.m[3], R.m[4], R.m[5], R.m[6], R.m[7], R.m[8],
                     pose.pos.x, pose.pos.y, pose.pos.z);
    return poise_atomic_write(path, text, (size_t)n, err);
}

int poise_synth_calibration(const poise_scene *s, const char *out_dir, uint64_t seed,
                            poise_renderer **rs, int nthreads, const poise_synth_options *opt,
                            poise_error *err) {
    int rc = -1, ncam = s->rig.ncameras, nframes = s->calibration.frames;
    char *dir = join(out_dir, "calib");
    poise_board board, floor;
    poise_render_tag *tags = NULL;
    synth_unit *units = NULL;
    uint8_t *pix = NULL;
    double *vis = NULL;
    poise_atomic_file csv = {0};
    poise_video_writer *w = NULL;
    char *path = NULL;
    if (!dir) return poise_error_set(err, "out of memory");
    if (poise_synth_mkdirs(dir, err) ||
        load_board(s->calibration.board, 5, 7, 0.06, 0.018, 200, &board, err) ||
        load_board(s->calibration.floor_board, 6, 8, 0.15, 0.04, 300, &floor, err))
        goto done;
    int nb = poise_board_tag_count(&board), nfl = poise_board_tag_count(&floor);
    int ntmax = nb > nfl ? nb : nfl;
    size_t npix = 0;
    for (int c = 0; c < ncam; c++) {
        size_t n = (size_t)s->rig.cameras[c].width * (size_t)s->rig.cameras[c].height;
        if (n > npix) npix = n;
    }
    int batch = ncam > 4 ? ncam : 4;
    tags = calloc((size_t)batch * (size_t)ntmax, sizeof *tags);
    units = calloc((size_t)batch, sizeof *units);
    pix = malloc(npix * (size_t)batch);
    vis = calloc((size_t)batch * (size_t)ntmax, sizeof *vis);
    poise_render_subframe *subs = calloc((size_t)batch, sizeof *subs);
    if (!tags || !units || !pix || !vis || !subs) {
        free(subs);
        poise_error_set(err, "out of memory");
        goto done;
    }
    free(path), path = join(dir, "board.json");
    if (!path || poise_board_save(path, &board, err)) goto done_subs;
    free(path), path = join(dir, "floor_board.json");
    if (!path || poise_board_save(path, &floor, err)) goto done_subs;

    /* Intrinsics sweeps: one video per camera, frames rendered `batch` at a time. */
    free(path), path = join(dir, "intrinsics_corners.csv");
    if (!path || poise_atomic_open(&csv, path, err)) goto done_subs;
    synth_corners_header(csv.fp, "intrinsics board sweeps", ncam, s->rig.cameras, nframes);
    for (int c = 0; c < ncam; c++) {
        const poise_camera *cam = &s->rig.cameras[c];
        char name[POISE_CAMERA_NAME_MAX + 8];
        snprintf(name, sizeof name, "%s.avi", cam->name);
        free(path), path = join(dir, name);
        if (!path) goto done_subs;
        if (opt->videos && poise_video_writer_open(path, cam->width, cam->height, s->fps,
                                                   s->render.quality, &w, err))
            goto done_subs;
        for (int f0 = 0; f0 < nframes; f0 += batch) {
            int nf = nframes - f0 < batch ? nframes - f0 : batch;
            for (int i = 0; i < nf; i++) {
                poise_render_tag *t = tags + (size_t)i * (size_t)ntmax;
                board_tags(&board, sweep_pose(cam, &board, f0 + i, nframes), t);
                subs[i] = (poise_render_subframe){NULL, NULL, t, nb, NULL, 0};
                units[i] = (synth_unit){cam,
                                        &subs[i],
                                        1,
                                        synth_seed(seed, f0 + i, c, 2),
                                        pix + (size_t)i * npix,
                                        vis + (size_t)i * (size_t)ntmax};
            }
            if (synth_render_units(rs, nthreads, units, nf, err)) goto done_subs;
            for (int i = 0; i < nf; i++) {
                synth_corners_rows(csv.fp, f0 + i, c, cam, tags + (size_t)i * (size_t)ntmax, nb,
                                   NULL, units[i].visible);
                poise_image img = {cam->width, cam->height, cam->width, units[i].pixels};
                if (w && poise_video_writer_write_gray(w, &img, err)) goto done_subs;
            }
            if (opt->progress)
                opt->progress(opt->progress_ctx, "calibration", c * nframes + f0 + nf,
                              ncam * nframes + ncam);
        }
        if (w) {
            int crc = poise_video_writer_close(w, err);
            w = NULL;
            if (crc) goto done_subs;
        }
    }
    if (poise_atomic_commit(&csv, err)) goto done_subs;
    csv.fp = NULL;

    /* Floor board: lying face up, centred on the world origin, FLOOR_BOARD_HEIGHT up. */
    double W, H;
    board_extent(&floor, &W, &H);
    poise_mat3 Rf = poise_board_floor_rotation();
    poise_xform fpose = {poise_mat3_to_quat(Rf), poise_v3(0, 0, 0)};
    fpose.pos = poise_v3_sub(poise_v3(0, FLOOR_BOARD_HEIGHT, 0),
                             poise_quat_rotate(fpose.rot, poise_v3(0.5 * W, 0.5 * H, 0)));
    free(path), path = join(dir, "floor_pose.json");
    if (!path || write_floor_pose(path, fpose, err)) goto done_subs;
    board_tags(&floor, fpose, tags);
    for (int c = 0; c < ncam; c++) {
        subs[c] = (poise_render_subframe){NULL, NULL, tags, nfl, NULL, 0};
        units[c] = (synth_unit){&s->rig.cameras[c],
                                &subs[c],
                                1,
                                synth_seed(seed, 0, c, 3),
                                pix + (size_t)c * npix,
                                vis + (size_t)c * (size_t)ntmax};
    }
    if (synth_render_units(rs, nthreads, units, ncam, err)) goto done_subs;
    free(path), path = join(dir, "floor_corners.csv");
    if (!path || poise_atomic_open(&csv, path, err)) goto done_subs;
    synth_corners_header(csv.fp, "floor board stills", ncam, s->rig.cameras, 1);
    for (int c = 0; c < ncam; c++) {
        const poise_camera *cam = &s->rig.cameras[c];
        synth_corners_rows(csv.fp, 0, c, cam, tags, nfl, NULL, units[c].visible);
        char name[POISE_CAMERA_NAME_MAX + 16];
        snprintf(name, sizeof name, "floor_%s.png", cam->name);
        free(path), path = join(dir, name);
        poise_image img = {cam->width, cam->height, cam->width, units[c].pixels};
        if (!path || (opt->videos && poise_image_save_gray(path, &img, err))) goto done_subs;
    }
    free(path), path = join(dir, "floor_corners.csv");
    if (poise_atomic_commit(&csv, err)) goto done_subs;
    csv.fp = NULL;
    if (opt->progress) opt->progress(opt->progress_ctx, "calibration", 1, 1);
    rc = 0;
done_subs:
    free(subs);
done:
    if (csv.fp) poise_atomic_abort(&csv);
    poise_video_writer_abort(w);
    free(path), free(dir), free(tags), free(units), free(pix), free(vis);
    return rc;
}
