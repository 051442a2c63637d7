/* The tag tracker (capture/poise/track.h): chunked frame-parallel detection with a
 * region-of-interest mode. */
#include "poise/track.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "poise/video.h"
#include "track_decode.h"

void poise_track_options_default(poise_track_options *o) {
    memset(o, 0, sizeof *o);
    poise_tag_options_default(&o->tag);
    o->threads = 2;
    o->roi = 1;
    o->full_every = 8;
    o->roi_margin = 0.75;
    o->roi_min_margin = 24;
    o->lost_frames = 8;
    o->chunk = 48;
    o->frame_step = 1;
    o->grey_decode = 1;
    o->roi_union_every = 1;
    o->follow = 0;
    poise_tag_follow_options_default(&o->follow_opts);
}

/* ---- per-chunk ROI state ---- */

typedef struct tag_track {
    int id;
    double c1[4][2], c2[4][2]; /* last and previous sighting */
    int f1, f2;                /* their frames (f2 < 0: one sighting only) */
    int alive;
} tag_track;

typedef struct rect {
    int x0, y0, x1, y1; /* [x0, x1) x [y0, y1) */
} rect;

typedef struct worker_state {
    poise_tag_detector *det;
    poise_tag_list found, frame_dets;
    tag_track *tracks;
    int ntracks, cap_tracks;
    rect *rects;
    int cap_rects;
    poise_image *frames; /* chunk buffer */
    int cap_frames;
    poise_track_row *rows;
    size_t nrows, cap_rows;
    long full_passes, roi_passes, roi_frames, followed;
    double roi_area_sum;
    /* Tag bitmaps by id for following and refining (NULL data: not loaded yet). */
    poise_image *bitmaps;
    int nbitmaps, black_cells;
} worker_state;

/* The bitmap of tag id (loaded once), or NULL (unknown id, out of memory). */
static const poise_image *bitmap_of(worker_state *w, const char *family, int id) {
    if (id < 0 || id > 1000000) return NULL;
    if (id >= w->nbitmaps) {
        int n = id + 1 > 2 * w->nbitmaps ? id + 1 : 2 * w->nbitmaps;
        poise_image *p = realloc(w->bitmaps, (size_t)n * sizeof *p);
        if (!p) return NULL;
        memset(p + w->nbitmaps, 0, (size_t)(n - w->nbitmaps) * sizeof *p);
        w->bitmaps = p, w->nbitmaps = n;
    }
    poise_error e;
    if (!w->bitmaps[id].data && poise_tag_bitmap(family, id, &w->bitmaps[id], &w->black_cells, &e))
        return NULL;
    return &w->bitmaps[id];
}

static int push_rect(worker_state *w, int *n, rect r) {
    if (*n == w->cap_rects) {
        int cap = w->cap_rects ? 2 * w->cap_rects : 32;
        rect *p = realloc(w->rects, (size_t)cap * sizeof *p);
        if (!p) return -1;
        w->rects = p, w->cap_rects = cap;
    }
    w->rects[(*n)++] = r;
    return 0;
}

static int overlaps(rect a, rect b) {
    return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1;
}

/* Merges overlapping rectangles until none overlap; returns the new count. */
static int merge_rects(rect *r, int n) {
    for (int changed = 1; changed;) {
        changed = 0;
        for (int i = 0; i < n; i++)
            for (int j = i + 1; j < n; j++) {
                if (!overlaps(r[i], r[j])) continue;
                r[i].x0 = r[i].x0 < r[j].x0 ? r[i].x0 : r[j].x0;
                r[i].y0 = r[i].y0 < r[j].y0 ? r[i].y0 : r[j].y0;
                r[i].x1 = r[i].x1 > r[j].x1 ? r[i].x1 : r[j].x1;
                r[i].y1 = r[i].y1 > r[j].y1 ? r[i].y1 : r[j].y1;
                r[j--] = r[--n];
                changed = 1;
            }
    }
    return n;
}

/* Predicted region of a track at frame f (pixels), before clipping. */
static rect predict_rect(const tag_track *t, int f, const poise_track_options *o) {
    double pred[4][2];
    double vel[2] = {0, 0};
    if (t->f2 >= 0 && t->f1 > t->f2) {
        for (int a = 0; a < 2; a++) {
            double s = 0;
            for (int k = 0; k < 4; k++)
                s += t->c1[k][a] - t->c2[k][a];
            vel[a] = 0.25 * s / (t->f1 - t->f2);
        }
    }
    int dt = f - t->f1;
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int k = 0; k < 4; k++)
        for (int a = 0; a < 2; a++) {
            pred[k][a] = t->c1[k][a] + vel[a] * dt;
            lo[a] = fmin(lo[a], pred[k][a]), hi[a] = fmax(hi[a], pred[k][a]);
        }
    double size = fmax(hi[0] - lo[0], hi[1] - lo[1]);
    /* Margin: fraction of the tag, the motion uncertainty, and widening while lost
     * (dt > 1 means the tag was missed at least once). */
    double m = fmax(o->roi_margin * size, (double)o->roi_min_margin);
    m += 0.5 * (fabs(vel[0]) + fabs(vel[1])) * dt + (dt - 1) * 0.25 * size;
    rect r = {(int)floor(lo[0] - m), (int)floor(lo[1] - m), (int)ceil(hi[0] + m) + 1,
              (int)ceil(hi[1] + m) + 1};
    return r;
}

/* Predicted corners of a track at frame f: each corner at constant velocity. */
static void predict_corners(const tag_track *t, int f, double pred[4][2]) {
    int dt = f - t->f1;
    for (int k = 0; k < 4; k++)
        for (int a = 0; a < 2; a++) {
            double v =
                t->f2 >= 0 && t->f1 != t->f2 ? (t->c1[k][a] - t->c2[k][a]) / (t->f1 - t->f2) : 0;
            pred[k][a] = t->c1[k][a] + v * dt;
        }
}

/* Following: tracks seen in the last o->follow frames (dir = +1; dir = -1: the
 * next ones, in the backward pass) but not detected in frame f are looked for at
 * their predicted corners (poise_tag_follow); found ones join w->frame_dets. */
static int follow_lost(worker_state *w, const poise_image *img, int f, int dir,
                       const poise_track_options *o, poise_error *err) {
    for (int i = 0; i < w->ntracks; i++) {
        tag_track *t = &w->tracks[i];
        int dt = dir * (f - t->f1);
        if (dt <= 0 || dt > o->follow) continue;
        int seen = 0;
        for (size_t d = 0; d < w->frame_dets.count && !seen; d++)
            seen = w->frame_dets.items[d].id == t->id;
        if (seen) continue;
        const poise_image *bits = bitmap_of(w, o->tag.family, t->id);
        if (!bits) continue;
        double pred[4][2];
        predict_corners(t, f, pred);
        poise_tag_detection det;
        int r = poise_tag_follow(img, bits, w->black_cells, pred, &o->follow_opts, &det);
        if (r < 0) return poise_error_set(err, "out of memory following tag %d", t->id);
        if (!r) continue;
        det.id = t->id;
        if (poise_tag_list_push(&w->frame_dets, &det)) return poise_error_set(err, "out of memory");
        w->followed++;
    }
    return 0;
}

/* Refining (o->refine_corners): each detection's corners re-fitted by aligning
 * the tag's pattern from them (poise_tag_follow with a 1 px search), kept when
 * verified and within 1 px of the detector's. */
static int refine_detections(worker_state *w, const poise_image *img, const poise_track_options *o,
                             poise_error *err) {
    poise_tag_follow_options fo = o->follow_opts;
    fo.search_px = 1;
    for (size_t d = 0; d < w->frame_dets.count; d++) {
        poise_tag_detection *t = &w->frame_dets.items[d], r;
        const poise_image *bits = bitmap_of(w, o->tag.family, t->id);
        if (!bits) continue;
        int rc = poise_tag_follow(img, bits, w->black_cells, t->corners, &fo, &r);
        if (rc < 0) return poise_error_set(err, "out of memory refining tag %d", t->id);
        double moved = 0;
        for (int k = 0; k < 4 && rc; k++)
            moved = fmax(moved, hypot(r.corners[k][0] - t->corners[k][0],
                                      r.corners[k][1] - t->corners[k][1]));
        if (rc && moved <= 1.0) {
            memcpy(t->corners, r.corners, sizeof t->corners);
            memcpy(t->centre, r.centre, sizeof t->centre);
        }
    }
    return 0;
}

/* Keeps the best of same-id detections that overlap (adjacent regions can both
 * see a tag on their common edge). */
static void dedupe(poise_tag_list *l) {
    for (size_t i = 0; i < l->count; i++)
        for (size_t j = i + 1; j < l->count; j++) {
            poise_tag_detection *a = &l->items[i], *b = &l->items[j];
            if (a->id != b->id) continue;
            double d = hypot(a->centre[0] - b->centre[0], a->centre[1] - b->centre[1]);
            double s =
                hypot(a->corners[0][0] - a->corners[2][0], a->corners[0][1] - a->corners[2][1]);
            if (d > 0.5 * s) continue;
            if (b->margin > a->margin) *a = *b;
            l->items[j--] = l->items[--l->count];
        }
}

static void update_tracks(worker_state *w, const poise_tag_list *dets, int f,
                          const poise_track_options *o) {
    for (int i = 0; i < w->ntracks; i++)
        w->tracks[i].alive = 0;
    for (size_t d = 0; d < dets->count; d++) {
        const poise_tag_detection *t = &dets->items[d];
        int i = 0;
        while (i < w->ntracks && w->tracks[i].id != t->id)
            i++;
        if (i == w->ntracks) {
            if (w->ntracks == w->cap_tracks) {
                int cap = w->cap_tracks ? 2 * w->cap_tracks : 32;
                tag_track *p = realloc(w->tracks, (size_t)cap * sizeof *p);
                if (!p) continue; /* out of memory: the tag is simply not tracked */
                w->tracks = p, w->cap_tracks = cap;
            }
            w->ntracks++;
            w->tracks[i].id = t->id;
            w->tracks[i].f1 = -1;
        }
        tag_track *tr = &w->tracks[i];
        if (tr->f1 >= 0) {
            memcpy(tr->c2, tr->c1, sizeof tr->c1);
            tr->f2 = tr->f1;
        } else {
            tr->f2 = -1;
        }
        memcpy(tr->c1, t->corners, sizeof tr->c1);
        tr->f1 = f;
        tr->alive = 1;
    }
    /* Drop tracks lost for too long. */
    int keep = o->lost_frames > o->follow ? o->lost_frames : o->follow;
    for (int i = 0; i < w->ntracks; i++)
        if (!w->tracks[i].alive && abs(f - w->tracks[i].f1) > keep)
            w->tracks[i--] = w->tracks[--w->ntracks];
}

static void clear_tracks(worker_state *w) {
    w->ntracks = 0;
}

/* Detects tags in one frame (full or ROI) into w->frame_dets. */
static int detect_frame(worker_state *w, const poise_image *img, int f, int full,
                        const poise_track_options *o, poise_error *err) {
    w->frame_dets.count = 0;
    if (!full) {
        int n = 0;
        /* Align regions to the detector's decimation/threshold tile grid (4 decimated
         * pixels) so a region sees the same pixels as the full frame does. */
        int align = 4 * (int)ceil(o->tag.decimate);
        for (int i = 0; i < w->ntracks; i++) {
            rect r = predict_rect(&w->tracks[i], f, o);
            r.x0 = r.x0 < 0 ? 0 : r.x0 / align * align;
            r.y0 = r.y0 < 0 ? 0 : r.y0 / align * align;
            if (r.x1 > img->width) r.x1 = img->width;
            if (r.y1 > img->height) r.y1 = img->height;
            if (r.x1 - r.x0 < 8 || r.y1 - r.y0 < 8) continue;
            if (push_rect(w, &n, r)) return poise_error_set(err, "out of memory");
        }
        n = merge_rects(w->rects, n);
        /* Every union_every-th frame, one region around all of them: tags that come
         * into view (a body turning) do so next to the tags already seen, and are
         * found here rather than at the next full pass. */
        if (o->roi_union_every > 0 && f % o->roi_union_every == 0 && n > 1) {
            rect u = w->rects[0];
            for (int i = 1; i < n; i++) {
                u.x0 = w->rects[i].x0 < u.x0 ? w->rects[i].x0 : u.x0;
                u.y0 = w->rects[i].y0 < u.y0 ? w->rects[i].y0 : u.y0;
                u.x1 = w->rects[i].x1 > u.x1 ? w->rects[i].x1 : u.x1;
                u.y1 = w->rects[i].y1 > u.y1 ? w->rects[i].y1 : u.y1;
            }
            w->rects[0] = u;
            n = 1;
        }
        double area = 0;
        for (int i = 0; i < n; i++)
            area += (double)(w->rects[i].x1 - w->rects[i].x0) * (w->rects[i].y1 - w->rects[i].y0);
        area /= (double)img->width * img->height;
        if (area > 0.6) {
            full = 1; /* regions cover most of the frame: one pass is cheaper */
        } else {
            w->roi_frames++;
            w->roi_area_sum += area;
            for (int i = 0; i < n; i++) {
                rect r = w->rects[i];
                if (poise_tag_detect_region(w->det, img, r.x0, r.y0, r.x1 - r.x0, r.y1 - r.y0,
                                            &w->frame_dets, err))
                    return -1;
                w->roi_passes++;
            }
            dedupe(&w->frame_dets);
        }
    }
    if (full) {
        if (poise_tag_detect(w->det, img, &w->frame_dets, err)) return -1;
        w->full_passes++;
    }
    if (o->refine_corners && refine_detections(w, img, o, err)) return -1;
    if (o->follow > 0 && follow_lost(w, img, f, 1, o, err)) return -1;
    update_tracks(w, &w->frame_dets, f, o);
    return 0;
}

/* ---- the worker pool ---- */

typedef struct camera_state {
    const poise_frame_source *src;
    pthread_mutex_t lock;
    pthread_cond_t turn;
    long next_chunk; /* the chunk whose frames are read next */
    int ended;       /* the source returned 0 (or failed) */
    int frames;      /* frames read so far */
} camera_state;

typedef struct pool {
    const poise_track_options *opts;
    camera_state *cams;
    int ncams;
    pthread_mutex_t lock; /* guards everything below */
    long next_job;
    int failed;
    poise_error err;
    long done;
    poise_tracks *out;
    int ended[POISE_TRACKS_MAX_CAMERAS]; /* copy of camera_state.ended, under lock */
    long full_passes, roi_passes, roi_frames, followed;
    double roi_area_sum;
} pool;

static void pool_fail(pool *p, const poise_error *e) {
    pthread_mutex_lock(&p->lock);
    if (!p->failed) p->err = *e, p->failed = 1;
    pthread_mutex_unlock(&p->lock);
}

/* Reads chunk k of camera c into w->frames; returns the number of frames (0..chunk)
 * and sets *first to the chunk's first frame index; -1 on error. */
static int read_chunk(pool *p, worker_state *w, int c, long k, int *first, poise_error *err) {
    camera_state *cs = &p->cams[c];
    const int chunk = p->opts->chunk;
    pthread_mutex_lock(&cs->lock);
    while (cs->next_chunk != k)
        pthread_cond_wait(&cs->turn, &cs->lock);
    int n = 0, rc = 0;
    *first = cs->frames;
    while (!cs->ended && n < chunk) {
        int r = cs->src->read(cs->src->ctx, &w->frames[n], err);
        if (r < 0) {
            poise_error_prefix(err, "%s: frame %d", cs->src->name ? cs->src->name : "source",
                               cs->frames);
            cs->ended = 1;
            rc = -1;
            break;
        }
        if (r == 0) {
            cs->ended = 1;
            break;
        }
        n++, cs->frames++;
    }
    cs->next_chunk++;
    pthread_cond_broadcast(&cs->turn);
    pthread_mutex_unlock(&cs->lock);
    return rc ? -1 : n;
}

static int push_row(worker_state *w, int f, int c, const poise_tag_detection *t) {
    if (w->nrows == w->cap_rows) {
        size_t cap = w->cap_rows ? 2 * w->cap_rows : 256;
        poise_track_row *q = realloc(w->rows, cap * sizeof *q);
        if (!q) return -1;
        w->rows = q, w->cap_rows = cap;
    }
    poise_track_row *r = &w->rows[w->nrows++];
    r->frame = f, r->camera = c, r->tag_id = t->id, r->margin = t->margin;
    memcpy(r->corners, t->corners, sizeof r->corners);
    return 0;
}

/* Following backwards (opts.follow): the chunk's frames from last to first, the
 * tracks fed by the forward pass's rows, so that a tag is also followed into the
 * frames before the detector first found it. Found rows are appended. */
static int follow_backwards(worker_state *w, int c, int first, int n, const poise_track_options *o,
                            poise_error *err) {
    clear_tracks(w);
    size_t end = w->nrows; /* forward rows [0, end) not yet used; frames ascending */
    for (int i = n - 1; i >= 0; i--) {
        int f = first + i;
        if (f % o->frame_step) continue;
        size_t b = end;
        while (b > 0 && w->rows[b - 1].frame == f)
            b--;
        w->frame_dets.count = 0;
        for (size_t r = b; r < end; r++) {
            poise_tag_detection t = {.id = w->rows[r].tag_id, .margin = w->rows[r].margin};
            memcpy(t.corners, w->rows[r].corners, sizeof t.corners);
            if (poise_tag_list_push(&w->frame_dets, &t))
                return poise_error_set(err, "out of memory");
        }
        size_t known = w->frame_dets.count;
        end = b;
        if (follow_lost(w, &w->frames[i], f, -1, o, err)) return -1;
        for (size_t d = known; d < w->frame_dets.count; d++)
            if (push_row(w, f, c, &w->frame_dets.items[d]))
                return poise_error_set(err, "out of memory");
        update_tracks(w, &w->frame_dets, f, o);
    }
    return 0;
}

static int process_chunk(pool *p, worker_state *w, int c, int first, int n, poise_error *err) {
    const poise_track_options *o = p->opts;
    clear_tracks(w);
    w->nrows = 0;
    int since_full = 0, first_detected = 1;
    for (int i = 0; i < n; i++) {
        int f = first + i;
        if (f % o->frame_step) continue;
        int full = !o->roi || first_detected || since_full >= o->full_every - 1;
        first_detected = 0;
        if (detect_frame(w, &w->frames[i], f, full, o, err)) return -1;
        since_full = full ? 0 : since_full + 1;
        for (size_t d = 0; d < w->frame_dets.count; d++)
            if (push_row(w, f, c, &w->frame_dets.items[d]))
                return poise_error_set(err, "out of memory");
    }
    if (o->follow > 0 && follow_backwards(w, c, first, n, o, err)) return -1;
    return 0;
}

static void *worker_main(void *arg) {
    pool *p = ((void **)arg)[0];
    worker_state *w = ((void **)arg)[1];
    poise_error err;
    for (;;) {
        /* Decide and take the job under one lock: a job once taken is always read
         * (read_chunk hands each camera's chunks over in order, so an abandoned job
         * would block the next one forever). */
        pthread_mutex_lock(&p->lock);
        int all_ended = 1;
        for (int c = 0; c < p->ncams; c++)
            all_ended &= p->ended[c];
        if (p->failed || all_ended) {
            pthread_mutex_unlock(&p->lock);
            break;
        }
        long job = p->next_job++;
        pthread_mutex_unlock(&p->lock);
        int c = (int)(job % p->ncams), first = 0;
        long k = job / p->ncams;
        int n = read_chunk(p, w, c, k, &first, &err);
        if (n < p->opts->chunk) {
            pthread_mutex_lock(&p->lock);
            p->ended[c] = 1;
            pthread_mutex_unlock(&p->lock);
        }
        if (n < 0 || (n > 0 && process_chunk(p, w, c, first, n, &err))) {
            pool_fail(p, &err);
            break;
        }
        if (n == 0) continue;
        pthread_mutex_lock(&p->lock);
        for (size_t i = 0; i < w->nrows && !p->failed; i++)
            if (poise_tracks_push(p->out, &w->rows[i], &err)) p->failed = 1, p->err = err;
        p->done += n;
        p->full_passes += w->full_passes, p->roi_passes += w->roi_passes;
        p->roi_frames += w->roi_frames, p->roi_area_sum += w->roi_area_sum;
        p->followed += w->followed;
        w->full_passes = w->roi_passes = w->roi_frames = w->followed = 0, w->roi_area_sum = 0;
        if (p->opts->progress) p->opts->progress(p->opts->progress_ctx, p->done, 0);
        pthread_mutex_unlock(&p->lock);
    }
    return NULL;
}

static int check_options(const poise_track_options *o, poise_error *err) {
    if (o->threads < 1 || o->threads > 64)
        return poise_error_set(err, "threads %d out of range (1..64)", o->threads);
    if (o->full_every < 1) return poise_error_set(err, "full_every must be >= 1");
    if (o->chunk < 1 || o->chunk > 4096)
        return poise_error_set(err, "chunk %d out of range (1..4096)", o->chunk);
    if (o->frame_step < 1) return poise_error_set(err, "frame_step must be >= 1");
    if (o->roi_union_every < 0) return poise_error_set(err, "roi_union_every must be >= 0");
    if (o->follow < 0 || o->follow > 1000) return poise_error_set(err, "follow must be 0..1000");
    const poise_tag_follow_options *fo = &o->follow_opts;
    if (fo->max_mismatches < 0 || !(fo->min_contrast >= 0) || !(fo->search_px >= 0) ||
        !(fo->psf_px > 0 && fo->psf_px <= 5) || !(fo->grey_band >= 0 && fo->grey_band < 0.5))
        return poise_error_set(err, "follow options out of range (mismatches >= 0, contrast >= 0, "
                                    "search >= 0 px, psf in (0, 5] px, grey band in [0, 0.5))");
    if (!(o->roi_margin >= 0) || o->roi_min_margin < 0 || o->lost_frames < 0)
        return poise_error_set(err, "ROI margins and lost_frames must be >= 0");
    return 0;
}

int poise_track_sources(const poise_frame_source *sources, int ncams,
                        const poise_track_options *opts, poise_tracks *out,
                        poise_track_stats *stats, poise_error *err) {
    if (stats) memset(stats, 0, sizeof *stats);
    if (ncams < 1 || ncams > POISE_TRACKS_MAX_CAMERAS)
        return poise_error_set(err, "%d cameras: expected 1..%d", ncams, POISE_TRACKS_MAX_CAMERAS);
    if (check_options(opts, err)) return -1;
    int nw = opts->threads;
    pool p;
    memset(&p, 0, sizeof p);
    p.opts = opts, p.ncams = ncams, p.out = out;
    pthread_mutex_init(&p.lock, NULL);
    p.cams = calloc((size_t)ncams, sizeof *p.cams);
    worker_state *ws = calloc((size_t)nw, sizeof *ws);
    pthread_t *th = calloc((size_t)nw, sizeof *th);
    void *(*args)[2] = calloc((size_t)nw, sizeof *args);
    int rc = 0;
    if (!p.cams || !ws || !th || !args) {
        rc = poise_error_set(err, "out of memory");
        goto done;
    }
    for (int c = 0; c < ncams; c++) {
        p.cams[c].src = &sources[c];
        pthread_mutex_init(&p.cams[c].lock, NULL);
        pthread_cond_init(&p.cams[c].turn, NULL);
    }
    for (int i = 0; i < nw; i++) {
        if (poise_tag_detector_create(&opts->tag, &ws[i].det, err)) {
            rc = -1;
            goto done;
        }
        ws[i].frames = calloc((size_t)opts->chunk, sizeof *ws[i].frames);
        if (!ws[i].frames) {
            rc = poise_error_set(err, "out of memory");
            goto done;
        }
    }
    int started = 0;
    for (int i = 0; i < nw; i++) {
        args[i][0] = &p, args[i][1] = &ws[i];
        if (pthread_create(&th[i], NULL, worker_main, args[i])) break;
        started++;
    }
    if (!started) {
        rc = poise_error_set(err, "cannot start worker threads");
        goto done;
    }
    for (int i = 0; i < started; i++)
        pthread_join(th[i], NULL);
    if (p.failed) {
        *err = p.err;
        rc = -1;
        goto done;
    }
    int maxf = 0;
    for (int c = 0; c < ncams; c++)
        maxf = p.cams[c].frames > maxf ? p.cams[c].frames : maxf;
    out->ncameras = ncams;
    out->nframes = maxf;
    if (opts->tag.family) snprintf(out->family, sizeof out->family, "%s", opts->tag.family);
    if (stats) {
        for (int c = 0; c < ncams; c++) {
            stats->frames += p.cams[c].frames;
            stats->frames_per_camera[c] = p.cams[c].frames;
            stats->detected_frames += (p.cams[c].frames + opts->frame_step - 1) / opts->frame_step;
        }
        stats->full_passes = p.full_passes, stats->roi_passes = p.roi_passes;
        stats->roi_area = p.roi_frames ? p.roi_area_sum / p.roi_frames : 0;
        stats->detections = (long)out->count;
        stats->followed = p.followed;
    }
done:
    if (ws)
        for (int i = 0; i < nw; i++) {
            poise_tag_detector_free(ws[i].det);
            if (ws[i].frames)
                for (int k = 0; k < opts->chunk; k++)
                    poise_image_free(&ws[i].frames[k]);
            free(ws[i].frames);
            poise_tag_list_free(&ws[i].found);
            poise_tag_list_free(&ws[i].frame_dets);
            for (int k = 0; k < ws[i].nbitmaps; k++)
                poise_image_free(&ws[i].bitmaps[k]);
            free(ws[i].bitmaps);
            free(ws[i].tracks), free(ws[i].rects), free(ws[i].rows);
        }
    if (p.cams)
        for (int c = 0; c < ncams; c++) {
            pthread_mutex_destroy(&p.cams[c].lock);
            pthread_cond_destroy(&p.cams[c].turn);
        }
    free(p.cams), free(ws), free(th), free(args);
    pthread_mutex_destroy(&p.lock);
    if (rc) poise_tracks_free(out);
    return rc;
}

/* ---- video and image sources ---- */

typedef struct video_ctx {
    poise_video_reader *reader; /* opened for every video: size, frame count, fallback */
    track_mjpg_reader *mjpg;    /* MJPG videos: grey decoding of the luma alone */
} video_ctx;

static int video_read(void *ctx, poise_image *frame, poise_error *err) {
    video_ctx *v = ctx;
    if (v->mjpg) return track_mjpg_read_gray(v->mjpg, frame, err);
    return poise_video_reader_read_gray(v->reader, frame, err);
}

int poise_track_videos(const char *const *paths, int ncams, const int *expect_w,
                       const int *expect_h, const poise_track_options *opts, poise_tracks *out,
                       poise_track_stats *stats, poise_error *err) {
    if (ncams < 1 || ncams > POISE_TRACKS_MAX_CAMERAS)
        return poise_error_set(err, "%d videos: expected 1..%d", ncams, POISE_TRACKS_MAX_CAMERAS);
    video_ctx *vc = calloc((size_t)ncams, sizeof *vc);
    poise_frame_source *src = calloc((size_t)ncams, sizeof *src);
    poise_track_stats local;
    if (!stats) stats = &local;
    int rc = 0;
    if (!vc || !src) {
        rc = poise_error_set(err, "out of memory");
        goto done;
    }
    for (int c = 0; c < ncams; c++) {
        if (poise_video_reader_open(paths[c], &vc[c].reader, err)) {
            rc = -1;
            goto done;
        }
        int w = poise_video_reader_width(vc[c].reader), h = poise_video_reader_height(vc[c].reader);
        if (expect_w && expect_h && expect_w[c] > 0 && (w != expect_w[c] || h != expect_h[c])) {
            rc = poise_error_set(err, "%s: frames are %dx%d but camera %d of the rig is %dx%d",
                                 paths[c], w, h, c, expect_w[c], expect_h[c]);
            goto done;
        }
        double f0 = poise_video_reader_fps(vc[0].reader), fc = poise_video_reader_fps(vc[c].reader);
        if (c > 0 && f0 > 0 && fc > 0 && fabs(fc - f0) > 0.01 * f0) {
            rc = poise_error_set(err,
                                 "%s runs at %.6g frames/s but %s at %.6g: the cameras' videos "
                                 "must be synchronised at one frame rate",
                                 paths[c], fc, paths[0], f0);
            goto done;
        }
        int n0 = poise_video_reader_frame_count(vc[0].reader),
            nc = poise_video_reader_frame_count(vc[c].reader);
        if (c > 0 && n0 > 0 && nc > 0 && n0 != nc) {
            rc = poise_error_set(err,
                                 "%s has %d frames but %s has %d: the cameras' videos must be "
                                 "synchronised and of equal length (trim them first)",
                                 paths[c], nc, paths[0], n0);
            goto done;
        }
        if (opts->grey_decode && track_mjpg_open(paths[c], &vc[c].mjpg, err) < 0) {
            rc = -1;
            goto done;
        }
        src[c].ctx = &vc[c], src[c].read = video_read, src[c].name = paths[c];
    }
    if ((rc = poise_track_sources(src, ncams, opts, out, stats, err))) goto done;
    out->fps = poise_video_reader_fps(vc[0].reader);
    if (!(out->fps >= POISE_FPS_MIN && out->fps <= POISE_FPS_MAX)) out->fps = 0; /* unknown */
    for (int c = 1; c < ncams; c++)
        if (stats->frames_per_camera[c] != stats->frames_per_camera[0]) {
            rc = poise_error_set(err,
                                 "%s ended after %d frames but %s after %d: the videos must "
                                 "be synchronised and of equal length",
                                 paths[c], stats->frames_per_camera[c], paths[0],
                                 stats->frames_per_camera[0]);
            poise_tracks_free(out);
            goto done;
        }
    if (stats->frames == 0) {
        rc = poise_error_set(err, "%s: no frames could be read", paths[0]);
        poise_tracks_free(out);
    }
done:
    if (vc)
        for (int c = 0; c < ncams; c++) {
            poise_video_reader_close(vc[c].reader);
            track_mjpg_close(vc[c].mjpg);
        }
    free(vc), free(src);
    return rc;
}

typedef struct images_ctx {
    const char *const *paths;
    int n, next;
} images_ctx;

static int images_read(void *ctx, poise_image *frame, poise_error *err) {
    images_ctx *ic = ctx;
    if (ic->next >= ic->n) return 0;
    poise_image_free(frame);
    if (poise_image_load_gray(ic->paths[ic->next], frame, err)) return -1;
    ic->next++;
    return 1;
}

int poise_track_images(const char *const *paths, int n, const poise_track_options *opts,
                       poise_tracks *out, poise_track_stats *stats, poise_error *err) {
    if (n < 1) return poise_error_set(err, "no images given");
    images_ctx ic = {paths, n, 0};
    poise_frame_source src = {&ic, images_read, "images"};
    poise_track_options o = *opts;
    o.roi = 0;   /* stills have no temporal continuity */
    o.chunk = 1; /* one image per job: decoding and detection spread over threads */
    return poise_track_sources(&src, 1, &o, out, stats, err);
}
