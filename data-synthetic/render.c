/* The software renderer (render.h): frame orchestration, lens warp, noise, visibility. */
#include "render.h"

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "raster.h"
#include "render_internal.h"

#define ZNEAR 0.02          /* metres: geometry nearer to the camera plane is clipped */
#define FLOOR_HALF 25.0     /* metres: the floor quad spans [-25, 25]^2 */
#define BACKING_DEPTH 0.001 /* metres behind the black square */

#define CAM_CACHE 8 /* cameras whose lens map and background are kept */
#define MAP_STEP 4  /* lens map grid step, output pixels (interpolation error < 0.001 px) */

typedef struct cam_cache {
    int valid;
    unsigned long last_use;
    poise_camera cam;
    int mx0, my0;        /* margins (output pixels) left/top of the ideal image */
    int bw, bh;          /* ideal buffer size, samples */
    int gw, gh;          /* lens grid nodes; 0 = no lens */
    float *grid;         /* ideal-buffer (x, y) at output positions (-0.5 + MAP_STEP i, ...) */
    uint8_t *background; /* bw * bh * channels */
    uint8_t *inside;     /* lens only: 1 where an ideal sample lands inside the image */
} cam_cache;

struct poise_renderer {
    poise_render_options opt;
    /* tag family bitmaps: ncodes x (tw x tw), 0 = black, 255 = white */
    int ncodes, tw, tag_lo, tag_hi;
    uint8_t *bitmaps;
    /* camera-dependent data of the last CAM_CACHE cameras; cc is the current one */
    cam_cache cache[CAM_CACHE];
    cam_cache *cc;
    unsigned long use_clock;
    int mx0, my0, bw, bh; /* copies of cc's, for brevity */
    /* buffers */
    raster_target tgt;
    size_t tgt_cap;
    float *lensrow; /* lens: N sub-rows x lens grid width x (x, y), one output row */
    size_t lensrow_cap;
    uint16_t *boxsum; /* lens, grey: N x N box sums of the ideal image at its resolution */
    size_t boxsum_cap;
    uint16_t *idbuf;
    float *accum;
    long accum_len;
    /* body mesh cache */
    int have_body;
    poise_body body;
    int nmesh;
    capsule_mesh mesh[POISE_CAPSULE_MAX];
    /* vertex scratch */
    poise_vec3 *vcam;
    double *vshade;
    int vcap;
    long *counts;
    int counts_cap;
};

void poise_render_options_default(poise_render_options *o) {
    memset(o, 0, sizeof *o);
    o->supersample = 2;
    o->channels = 1;
    o->floor = 1;
    o->floor_cell = 0.5;
    o->noise_sigma = 0;
    o->gain = 1;
    o->light = poise_v3(0.3, 1.0, 0.5);
    o->ambient = 0.45;
    o->body_rgb[0] = 200, o->body_rgb[1] = 170, o->body_rgb[2] = 140;
    o->family = "tag36h11";
    o->capsule_sides = 24;
}

/* ---- tags ---- */

void poise_tag_corners_local(double size, poise_vec3 out[4]) {
    double h = 0.5 * size;
    out[0] = poise_v3(-h, h, 0);
    out[1] = poise_v3(h, h, 0);
    out[2] = poise_v3(h, -h, 0);
    out[3] = poise_v3(-h, -h, 0);
}

static poise_xform tag_world(const poise_render_tag *tag, const poise_fk *fk) {
    if (tag->joint >= 0 && fk) return poise_xform_mul(fk->joint[tag->joint], tag->pose);
    return tag->pose;
}

void poise_tag_corners_world(const poise_render_tag *tag, const poise_fk *fk, poise_vec3 out[4]) {
    poise_vec3 local[4];
    poise_tag_corners_local(tag->size, local);
    poise_xform X = tag_world(tag, fk);
    for (int k = 0; k < 4; k++)
        out[k] = poise_xform_apply(X, local[k]);
}

int poise_tag_corners_px(const poise_camera *cam, const poise_render_tag *tag, const poise_fk *fk,
                         double px[4][2]) {
    poise_vec3 w[4];
    poise_tag_corners_world(tag, fk, w);
    int rc = 0;
    for (int k = 0; k < 4; k++)
        if (poise_camera_project(cam, w[k], px[k], NULL)) rc = -1;
    return rc;
}

typedef apriltag_family_t *(*family_create_fn)(void);
typedef void (*family_destroy_fn)(apriltag_family_t *);

static int load_family(poise_renderer *r, const char *name, poise_error *err) {
    static const struct {
        const char *name;
        family_create_fn create;
        family_destroy_fn destroy;
    } families[] = {{"tag36h11", tag36h11_create, tag36h11_destroy},
                    {"tag36h10", tag36h10_create, tag36h10_destroy},
                    {"tag25h9", tag25h9_create, tag25h9_destroy},
                    {"tag16h5", tag16h5_create, tag16h5_destroy}};
    for (size_t i = 0; i < sizeof families / sizeof families[0]; i++) {
        if (strcmp(families[i].name, name)) continue;
        apriltag_family_t *f = families[i].create();
        if (!f) return poise_error_set(err, "cannot create tag family %s", name);
        r->ncodes = (int)f->ncodes, r->tw = f->total_width;
        r->tag_lo = (f->total_width - f->width_at_border) / 2;
        r->tag_hi = r->tag_lo + f->width_at_border;
        r->bitmaps = malloc((size_t)r->ncodes * r->tw * r->tw);
        if (!r->bitmaps) {
            families[i].destroy(f);
            return poise_error_set(err, "out of memory for %s bitmaps", name);
        }
        for (int id = 0; id < r->ncodes; id++) {
            image_u8_t *im = apriltag_to_image(f, id);
            uint8_t *dst = r->bitmaps + (size_t)id * r->tw * r->tw;
            for (int y = 0; y < r->tw; y++)
                for (int x = 0; x < r->tw; x++)
                    dst[y * r->tw + x] =
                        (y < im->height && x < im->width && im->buf[y * im->stride + x] > 127) ? 255
                                                                                               : 0;
            image_u8_destroy(im);
        }
        families[i].destroy(f);
        return 0;
    }
    return poise_error_set(err,
                           "unknown tag family '%s' (expected tag36h11, tag36h10, tag25h9 or "
                           "tag16h5)",
                           name);
}

/* ---- lifetime ---- */

int poise_renderer_create(const poise_render_options *opt, poise_renderer **out, poise_error *err) {
    *out = NULL;
    poise_render_options o;
    if (opt)
        o = *opt;
    else
        poise_render_options_default(&o);
    if (o.supersample < 1 || o.supersample > 8)
        return poise_error_set(err, "render: supersample %d: expected 1..8", o.supersample);
    if (o.channels != 1 && o.channels != 3)
        return poise_error_set(err, "render: channels %d: expected 1 (grey) or 3 (RGB)",
                               o.channels);
    if (!(o.floor_cell > 0) || !isfinite(o.floor_cell))
        return poise_error_set(err, "render: floor_cell %g: expected > 0", o.floor_cell);
    if (!(o.noise_sigma >= 0) || !isfinite(o.noise_sigma))
        return poise_error_set(err, "render: noise_sigma %g: expected >= 0", o.noise_sigma);
    if (!(o.gain > 0) || !isfinite(o.gain))
        return poise_error_set(err, "render: gain %g: expected > 0", o.gain);
    if (!(o.ambient >= 0 && o.ambient <= 1))
        return poise_error_set(err, "render: ambient %g: expected 0..1", o.ambient);
    if (o.capsule_sides < 6 || o.capsule_sides > 256)
        return poise_error_set(err, "render: capsule_sides %d: expected 6..256", o.capsule_sides);
    if (!(poise_v3_norm(o.light) > 0))
        return poise_error_set(err, "render: light direction must be non-zero");
    o.light = poise_v3_normalize(o.light);
    poise_renderer *r = calloc(1, sizeof *r);
    if (!r) return poise_error_set(err, "render: out of memory");
    r->opt = o;
    r->opt.family = NULL; /* not kept: the caller's string may not outlive us */
    if (load_family(r, o.family ? o.family : "tag36h11", err)) {
        free(r);
        return -1;
    }
    *out = r;
    return 0;
}

static void free_meshes(poise_renderer *r) {
    for (int i = 0; i < r->nmesh; i++)
        capsule_mesh_free(&r->mesh[i]);
    r->nmesh = 0;
    r->have_body = 0;
}

void poise_renderer_destroy(poise_renderer *r) {
    if (!r) return;
    free_meshes(r);
    free(r->bitmaps);
    for (int i = 0; i < CAM_CACHE; i++) {
        free(r->cache[i].grid), free(r->cache[i].background), free(r->cache[i].inside);
    }
    free(r->lensrow);
    free(r->boxsum);
    free(r->tgt.color);
    free(r->tgt.invz);
    free(r->idbuf);
    free(r->accum);
    free(r->vcam);
    free(r->vshade);
    free(r->counts);
    free(r);
}

/* ---- camera cache: margins, lens map, background ---- */

static int same_camera(const poise_camera *a, const poise_camera *b) {
    size_t off = offsetof(poise_camera, width);
    return !memcmp((const char *)a + off, (const char *)b + off, sizeof *a - off);
}

static int has_distortion(const poise_camera *c) {
    for (int i = 0; i < 5; i++)
        if (c->dist[i] != 0) return 1;
    return 0;
}

/* Ideal (undistorted) pixel position of an output pixel position. */
static int ideal_of_pixel(const poise_camera *c, double u, double v, double *iu, double *iv) {
    poise_vec2 xd = poise_camera_pixel_to_distorted(c, (poise_vec2){u, v}), xn;
    int rc = poise_camera_undistort(c, xd, &xn);
    *iu = c->fx * xn.x + c->cx, *iv = c->fy * xn.y + c->cy;
    return rc;
}

static void background_colour(const poise_renderer *r, poise_vec3 dir, float rgb[3]) {
    double n = poise_v3_norm(dir);
    double el = n > 0 ? dir.y / n : 0;
    double az = atan2(dir.x, dir.z);
    int stripe = (int)floor(az * 18.0 / POISE_PI) & 1;
    double k = 0.5 + 0.5 * el; /* 0 down .. 1 up */
    float base[3] = {(float)(120 + 80 * k), (float)(125 + 85 * k), (float)(135 + 95 * k)};
    float d = stripe ? 10.0f : -10.0f;
    for (int c = 0; c < 3; c++)
        rgb[c] = base[c] + d;
    (void)r;
}

static int build_cache(const poise_renderer *r, const poise_camera *cam, cam_cache *e,
                       poise_error *err) {
    const int N = r->opt.supersample, W = cam->width, H = cam->height, C = r->opt.channels;
    int lens = has_distortion(cam);
    /* Margins: how far outside the image the undistorted border reaches. */
    double umin = -0.5, umax = W - 0.5, vmin = -0.5, vmax = H - 0.5;
    if (lens) {
        for (int side = 0; side < 4; side++) {
            int len = side < 2 ? W : H;
            for (int i = 0; i <= len; i += 2) {
                double u = side < 2 ? i - 0.5 : (side == 2 ? -0.5 : W - 0.5);
                double v = side < 2 ? (side == 0 ? -0.5 : H - 0.5) : i - 0.5;
                double iu, iv;
                if (ideal_of_pixel(cam, u, v, &iu, &iv)) continue;
                umin = fmin(umin, iu), umax = fmax(umax, iu);
                vmin = fmin(vmin, iv), vmax = fmax(vmax, iv);
            }
        }
    }
    int mx1 = 0, my1 = 0;
    e->mx0 = e->my0 = 0;
    if (lens) {
        e->mx0 = (int)fmin(ceil(-0.5 - umin) + 1, W / 2);
        e->my0 = (int)fmin(ceil(-0.5 - vmin) + 1, H / 2);
        mx1 = (int)fmin(ceil(umax - (W - 0.5)) + 1, W / 2);
        my1 = (int)fmin(ceil(vmax - (H - 0.5)) + 1, H / 2);
    }
    e->bw = (W + e->mx0 + mx1) * N, e->bh = (H + e->my0 + my1) * N;
    e->gw = e->gh = 0;
    if (lens) {
        e->gw = (W + MAP_STEP - 1) / MAP_STEP + 2, e->gh = (H + MAP_STEP - 1) / MAP_STEP + 2;
        e->grid = malloc(sizeof(float) * 2 * e->gw * e->gh);
        if (!e->grid) return poise_error_set(err, "render: out of memory");
        float *g = e->grid;
        for (int j = 0; j < e->gh; j++)
            for (int i = 0; i < e->gw; i++) {
                double iu, iv;
                ideal_of_pixel(cam, -0.5 + MAP_STEP * i, -0.5 + MAP_STEP * j, &iu, &iv);
                /* position in the box-filtered ideal image (output resolution) */
                *g++ = (float)(iu + e->mx0);
                *g++ = (float)(iv + e->my0);
            }
        e->inside = malloc((size_t)e->bw * e->bh);
        if (!e->inside) return poise_error_set(err, "render: out of memory");
        /* Per ideal pixel (N x N samples share it): the mask only matters within a pixel of
         * the image border. */
        for (int Y = 0; Y < e->bh / N; Y++)
            for (int X = 0; X < e->bw / N; X++) {
                poise_vec2 xn = {(X - e->mx0 - cam->cx) / cam->fx,
                                 (Y - e->my0 - cam->cy) / cam->fy};
                poise_vec2 p =
                    poise_camera_distorted_to_pixel(cam, poise_camera_distort(cam, xn, NULL));
                uint8_t in = p.x >= -0.5 && p.x < W - 0.5 && p.y >= -0.5 && p.y < H - 0.5;
                for (int j = 0; j < N; j++)
                    memset(e->inside + (size_t)(Y * N + j) * e->bw + (size_t)X * N, in, N);
            }
    }
    size_t ns = (size_t)e->bw * e->bh;
    e->background = malloc(ns * C);
    if (!e->background) return poise_error_set(err, "render: out of memory");
    /* Background by view direction (world), per ideal pixel (N x N samples share it: it is
     * smooth, and this is 1/N^2 of the atan2 calls). */
    poise_mat3 Rt = poise_mat3_transpose(cam->R);
    for (int Y = 0; Y < e->bh / N; Y++)
        for (int X = 0; X < e->bw / N; X++) {
            double u = X - e->mx0, v = Y - e->my0;
            poise_vec3 d =
                poise_mat3_apply(Rt, poise_v3((u - cam->cx) / cam->fx, (v - cam->cy) / cam->fy, 1));
            float rgb[3];
            background_colour(r, d, rgb);
            uint8_t px[3];
            if (C == 1)
                px[0] = (uint8_t)(0.299f * rgb[0] + 0.587f * rgb[1] + 0.114f * rgb[2] + 0.5f);
            else
                for (int c = 0; c < 3; c++)
                    px[c] = (uint8_t)(rgb[c] + 0.5f);
            for (int j = 0; j < N; j++) {
                uint8_t *dst = e->background + ((size_t)(Y * N + j) * e->bw + (size_t)X * N) * C;
                for (int i = 0; i < N; i++)
                    for (int c = 0; c < C; c++)
                        dst[i * C + c] = px[c];
            }
        }
    e->cam = *cam;
    e->valid = 1;
    return 0;
}

static int prepare_camera(poise_renderer *r, const poise_camera *cam, poise_error *err) {
    cam_cache *e = NULL;
    for (int i = 0; i < CAM_CACHE && !e; i++)
        if (r->cache[i].valid && same_camera(&r->cache[i].cam, cam)) e = &r->cache[i];
    if (!e) {
        /* Replace the least recently used entry (or an empty one). */
        e = &r->cache[0];
        for (int i = 1; i < CAM_CACHE; i++)
            if (!r->cache[i].valid || (e->valid && r->cache[i].last_use < e->last_use))
                e = &r->cache[i];
        free(e->grid), free(e->background), free(e->inside);
        memset(e, 0, sizeof *e);
        if (build_cache(r, cam, e, err)) {
            free(e->grid), free(e->background), free(e->inside);
            memset(e, 0, sizeof *e);
            return -1;
        }
    }
    e->last_use = ++r->use_clock;
    r->cc = e;
    r->mx0 = e->mx0, r->my0 = e->my0, r->bw = e->bw, r->bh = e->bh;
    size_t ns = (size_t)e->bw * e->bh;
    if (ns > r->tgt_cap) {
        free(r->tgt.color), free(r->tgt.invz), free(r->idbuf);
        r->tgt.color = malloc(ns * r->opt.channels);
        r->tgt.invz = malloc(ns * sizeof(float));
        r->idbuf = calloc(ns, sizeof(uint16_t)); /* kept zero between frames (count_ids) */
        r->tgt_cap = ns;
        if (!r->tgt.color || !r->tgt.invz || !r->idbuf) {
            free(r->tgt.color), free(r->tgt.invz), free(r->idbuf);
            r->tgt.color = NULL, r->tgt.invz = NULL, r->idbuf = NULL, r->tgt_cap = 0;
            return poise_error_set(err, "render: out of memory for a %dx%d frame", cam->width,
                                   cam->height);
        }
    }
    r->tgt.w = e->bw, r->tgt.h = e->bh, r->tgt.channels = r->opt.channels;
    size_t nrow = (size_t)2 * e->gw * r->opt.supersample;
    if (e->gw && nrow > r->lensrow_cap) {
        free(r->lensrow);
        r->lensrow = malloc(sizeof(float) * nrow);
        r->lensrow_cap = r->lensrow ? nrow : 0;
        if (!r->lensrow) return poise_error_set(err, "render: out of memory");
    }
    size_t nbox = (size_t)e->bw * e->bh;
    if (e->gw && r->opt.channels == 1 && nbox > r->boxsum_cap) {
        free(r->boxsum);
        r->boxsum = malloc(sizeof(uint16_t) * nbox);
        r->boxsum_cap = r->boxsum ? nbox : 0;
        if (!r->boxsum) return poise_error_set(err, "render: out of memory");
    }
    return 0;
}

/* ---- geometry submission ---- */

typedef struct cam_vert {
    poise_vec3 p; /* camera frame */
    double a[2];  /* raw attributes (linear in 3-D) */
} cam_vert;

typedef struct draw_ctx {
    poise_renderer *r;
    double fxs, fys, cxs, cys; /* camera frame -> buffer coordinates */
} draw_ctx;

static raster_vert project_vert(const draw_ctx *d, const cam_vert *c, int perspective) {
    raster_vert v;
    double iz = 1.0 / c->p.z;
    v.x = d->fxs * c->p.x * iz + d->cxs;
    v.y = d->fys * c->p.y * iz + d->cys;
    v.iz = iz;
    v.a[0] = perspective ? c->a[0] * iz : c->a[0];
    v.a[1] = perspective ? c->a[1] * iz : c->a[1];
    return v;
}

static cam_vert lerp_vert(const cam_vert *a, const cam_vert *b, double t) {
    cam_vert v;
    v.p = poise_v3_lerp(a->p, b->p, t);
    v.a[0] = a->a[0] + (b->a[0] - a->a[0]) * t;
    v.a[1] = a->a[1] + (b->a[1] - a->a[1]) * t;
    return v;
}

/* Clips against z > ZNEAR, projects and rasterises. */
static void draw_tri(const draw_ctx *d, const cam_vert tri[3], const raster_material *m, int cull) {
    int perspective = m->kind == RASTER_TAG || m->kind == RASTER_FLOOR;
    if (tri[0].p.z > ZNEAR && tri[1].p.z > ZNEAR && tri[2].p.z > ZNEAR) {
        raster_vert v[3] = {project_vert(d, &tri[0], perspective),
                            project_vert(d, &tri[1], perspective),
                            project_vert(d, &tri[2], perspective)};
        raster_triangle(&d->r->tgt, v, m, cull);
        return;
    }
    cam_vert poly[4];
    int n = 0;
    for (int i = 0; i < 3; i++) {
        const cam_vert *a = &tri[i], *b = &tri[(i + 1) % 3];
        int ina = a->p.z > ZNEAR, inb = b->p.z > ZNEAR;
        if (ina) poly[n++] = *a;
        if (ina != inb) poly[n++] = lerp_vert(a, b, (ZNEAR - a->p.z) / (b->p.z - a->p.z));
    }
    if (n < 3) return;
    raster_vert pv[4];
    for (int i = 0; i < n; i++)
        pv[i] = project_vert(d, &poly[i], perspective);
    for (int i = 1; i + 1 < n; i++) {
        raster_vert v[3] = {pv[0], pv[i], pv[i + 1]};
        raster_triangle(&d->r->tgt, v, m, cull);
    }
}

static float lambert(const poise_renderer *r, poise_vec3 n) {
    double l = poise_v3_dot(n, r->opt.light);
    return (float)(r->opt.ambient + (1 - r->opt.ambient) * (l > 0 ? l : 0));
}

static void draw_floor(const draw_ctx *d, const poise_camera *cam) {
    poise_renderer *r = d->r;
    raster_material m = {0};
    m.kind = RASTER_FLOOR;
    m.cell = r->opt.floor_cell;
    m.shade = lambert(r, poise_v3(0, 1, 0));
    if (r->opt.channels == 1) {
        m.ink[0] = m.ink[1] = m.ink[2] = 95;
        m.paper[0] = m.paper[1] = m.paper[2] = 150;
    } else {
        m.ink[0] = 118, m.ink[1] = 126, m.ink[2] = 140;
        m.paper[0] = 152, m.paper[1] = 160, m.paper[2] = 172;
    }
    const double L = FLOOR_HALF;
    poise_vec3 w[4] = {{-L, 0, -L}, {-L, 0, L}, {L, 0, L}, {L, 0, -L}};
    cam_vert c[4];
    for (int k = 0; k < 4; k++) {
        c[k].p = poise_camera_to_cam(cam, w[k]);
        c[k].a[0] = w[k].x, c[k].a[1] = w[k].z;
    }
    cam_vert t0[3] = {c[0], c[1], c[2]}, t1[3] = {c[0], c[2], c[3]};
    draw_tri(d, t0, &m, 1);
    draw_tri(d, t1, &m, 1);
}

static int ensure_body_meshes(poise_renderer *r, const poise_body *body, poise_error *err) {
    if (r->have_body && !memcmp(&r->body, body, sizeof *body)) return 0;
    free_meshes(r);
    poise_capsule caps[POISE_CAPSULE_MAX];
    int n = poise_body_capsules(body, caps);
    int maxv = 0;
    for (int i = 0; i < n; i++) {
        if (capsule_mesh_build(&caps[i], r->opt.capsule_sides, &r->mesh[i])) {
            r->nmesh = i;
            free_meshes(r);
            return poise_error_set(err, "render: out of memory for body meshes");
        }
        r->nmesh = i + 1;
        if (r->mesh[i].nverts > maxv) maxv = r->mesh[i].nverts;
    }
    if (maxv > r->vcap) {
        free(r->vcam), free(r->vshade);
        r->vcam = malloc(sizeof *r->vcam * maxv);
        r->vshade = malloc(sizeof *r->vshade * maxv);
        if (!r->vcam || !r->vshade) {
            r->vcap = 0;
            free_meshes(r);
            return poise_error_set(err, "render: out of memory for body meshes");
        }
        r->vcap = maxv;
    }
    memcpy(&r->body, body, sizeof *body);
    r->have_body = 1;
    return 0;
}

static void draw_body(const draw_ctx *d, const poise_camera *cam, const poise_fk *fk) {
    poise_renderer *r = d->r;
    raster_material m = {0};
    m.kind = RASTER_SHADED;
    for (int c = 0; c < 3; c++)
        m.rgb[c] = r->opt.body_rgb[c];
    for (int i = 0; i < r->nmesh; i++) {
        const capsule_mesh *mesh = &r->mesh[i];
        poise_xform X = fk->joint[mesh->joint];
        for (int v = 0; v < mesh->nverts; v++) {
            poise_vec3 pw = poise_xform_apply(X, mesh->pos[v]);
            r->vcam[v] = poise_camera_to_cam(cam, pw);
            r->vshade[v] = lambert(r, poise_quat_rotate(X.rot, mesh->normal[v]));
        }
        for (int t = 0; t < mesh->ntris; t++) {
            cam_vert tri[3];
            for (int k = 0; k < 3; k++) {
                int vi = mesh->tri[t][k];
                tri[k].p = r->vcam[vi];
                tri[k].a[0] = r->vshade[vi], tri[k].a[1] = 0;
            }
            draw_tri(d, tri, &m, 1);
        }
    }
}

/* A planar quad in the tag frame, corners (x, y, z) with attributes, wound so that it
 * faces -z (the printed side). */
static void draw_tag_quad(const draw_ctx *d, const poise_camera *cam, poise_xform X, double h,
                          double z, const raster_material *m, double lo, double hi) {
    /* local corners in the order (-,-), (-,+), (+,+), (+,-): counter-clockwise about -z */
    const double sx[4] = {-1, -1, 1, 1}, sy[4] = {-1, 1, 1, -1};
    cam_vert c[4];
    for (int k = 0; k < 4; k++) {
        poise_vec3 pw = poise_xform_apply(X, poise_v3(sx[k] * h, sy[k] * h, z));
        c[k].p = poise_camera_to_cam(cam, pw);
        c[k].a[0] = sx[k] < 0 ? lo : hi; /* bitmap column */
        c[k].a[1] = sy[k] < 0 ? lo : hi; /* bitmap row */
    }
    cam_vert t0[3] = {c[0], c[1], c[2]}, t1[3] = {c[0], c[2], c[3]};
    draw_tri(d, t0, m, 1);
    draw_tri(d, t1, m, 1);
}

static void draw_tags(const draw_ctx *d, const poise_camera *cam, const poise_render_subframe *s,
                      const poise_fk *fk, int write_ids) {
    poise_renderer *r = d->r;
    for (int k = 0; k < s->ntags; k++) {
        const poise_render_tag *tag = &s->tags[k];
        poise_xform X = tag_world(tag, fk);
        float shade = lambert(r, poise_quat_rotate(X.rot, poise_v3(0, 0, -1)));
        raster_material back = {0};
        back.kind = RASTER_FLAT;
        back.rgb[0] = back.rgb[1] = back.rgb[2] = 225 * shade;
        if (tag->backing > 0)
            draw_tag_quad(d, cam, X, 0.5 * tag->size + tag->backing, BACKING_DEPTH, &back, 0, 0);
        raster_material m = {0};
        m.kind = RASTER_TAG;
        m.shade = shade;
        m.tex = r->bitmaps + (size_t)tag->id * r->tw * r->tw;
        m.tex_w = r->tw, m.tex_lo = r->tag_lo, m.tex_hi = r->tag_hi;
        m.ink[0] = m.ink[1] = m.ink[2] = 25;
        m.paper[0] = m.paper[1] = m.paper[2] = 225;
        m.id = write_ids ? (uint16_t)(k + 1) : 0;
        draw_tag_quad(d, cam, X, 0.5 * tag->size, 0, &m, r->tag_lo, r->tag_hi);
    }
}

static void draw_overlays(const draw_ctx *d, const poise_camera *cam,
                          const poise_render_subframe *s) {
    for (int i = 0; i < s->ntris; i++) {
        raster_material m = {0};
        m.kind = RASTER_FLAT;
        m.on_top = d->r->opt.overlays_on_top != 0;
        for (int c = 0; c < 3; c++)
            m.rgb[c] = s->tris[i].rgb[c];
        cam_vert tri[3];
        for (int k = 0; k < 3; k++) {
            tri[k].p = poise_camera_to_cam(cam, s->tris[i].v[k]);
            tri[k].a[0] = tri[k].a[1] = 0;
        }
        draw_tri(d, tri, &m, 0);
    }
}

/* ---- resolve: lens warp + box filter into the accumulator, tag sample counts ---- */

/* Counts, per tag, the ideal samples it won that land inside the output image (all of
 * them without a lens: there is no margin), over the id bounding box, and clears that
 * region so the id buffer is zero for the next frame. */
static void count_ids(poise_renderer *r) {
    raster_target *t = &r->tgt;
    if (t->id_x0 > t->id_x1) return;
    const uint8_t *inside = r->cc->gw ? r->cc->inside : NULL;
    for (int y = t->id_y0; y <= t->id_y1; y++) {
        uint16_t *id = r->idbuf + (long)y * t->w;
        const uint8_t *in = inside ? inside + (long)y * t->w : NULL;
        for (int x = t->id_x0; x <= t->id_x1; x++)
            if (id[x]) {
                if (!in || in[x]) r->counts[id[x] - 1]++;
                id[x] = 0;
            }
    }
}

static void resolve(poise_renderer *r, const poise_camera *cam) {
    const int N = r->opt.supersample, W = cam->width, H = cam->height, C = r->opt.channels;
    const int bw = r->bw, bh = r->bh;
    const uint8_t *col = r->tgt.color;
    float *acc = r->accum;
    const float inv = 1.0f / (N * N);
    if (!r->cc->gw && C == 1) {
        /* The common capture case, kept tight: grey, no lens. */
        for (int v = 0; v < H; v++) {
            float *a = acc + (long)v * W;
            for (int j = 0; j < N; j++) {
                long row = (long)((v + r->my0) * N + j) * bw + (long)r->mx0 * N;
                const uint8_t *c = col + row;
                for (int u = 0; u < W; u++, c += N) {
                    int sum = 0;
                    for (int i = 0; i < N; i++)
                        sum += c[i];
                    a[u] += sum * inv;
                }
            }
        }
        return;
    }
    if (!r->cc->gw) {
        for (int v = 0; v < H; v++)
            for (int u = 0; u < W; u++) {
                float sum[3] = {0, 0, 0};
                for (int j = 0; j < N; j++) {
                    long row = (long)((v + r->my0) * N + j) * bw + (long)(u + r->mx0) * N;
                    for (int i = 0; i < N; i++) {
                        const uint8_t *c = col + (row + i) * C;
                        for (int k = 0; k < C; k++)
                            sum[k] += c[k];
                    }
                }
                float *a = acc + ((long)v * W + u) * C;
                for (int k = 0; k < C; k++)
                    a[k] += sum[k] * inv;
            }
        return;
    }
    /* Lens: each output pixel averages N x N samples taken at the ideal (undistorted)
     * positions of N x N points spread evenly over it (the lens map interpolated from the
     * grid), each interpolated bilinearly between the ideal image's samples: the same
     * sampling as without a lens, through the lens. (Box-filtering the ideal image to
     * output resolution first and sampling that bilinearly adds a tent blur whose width
     * follows the sub-pixel phase of the lens map, so the blur changed across the image;
     * the detector's corners then drifted outward towards the image edges.) */
    const cam_cache *e = r->cc;
    const float xmax = bw - 1.001f, ymax = bh - 1.001f;
    /* The lens map is bilinear in each grid cell: interpolate it vertically once per
     * output row and sub-row (lensrow), so each sample only interpolates along x. The
     * map is stored in sample coordinates (centres) of the ideal image. */
    float *rows = r->lensrow;
    const int gw = e->gw;
    if (C == 1) {
        /* Grey (the capture case), same result faster: averaging N x N bilinear samples
         * one ideal sample apart equals one bilinear sample of the ideal image's N x N box
         * sums (the lens map's scale across one pixel is ~1). boxsum(X, Y) sums the
         * window [X, X + N) x [Y, Y + N), centred at X + (N - 1) / 2, so an output pixel
         * whose centre maps to ideal output position (ix, iy) reads boxsum at (ix N, iy N). */
        uint16_t *B = r->boxsum;
        for (int y = 0; y < bh; y++) {
            const uint8_t *c = col + (long)y * bw;
            uint16_t *o = B + (long)y * bw;
            for (int x = 0; x < bw; x++) {
                int sum = 0;
                for (int i = 0; i < N; i++)
                    sum += c[x + i < bw ? x + i : bw - 1];
                o[x] = (uint16_t)sum;
            }
        }
        for (int y = 0; y < bh; y++) { /* in place: row y only reads rows y..y+N-1 */
            uint16_t *o = B + (long)y * bw;
            for (int j = 1; j < N; j++) {
                const uint16_t *q = B + (long)(y + j < bh ? y + j : bh - 1) * bw;
                for (int x = 0; x < bw; x++)
                    o[x] += q[x];
            }
        }
        for (int v = 0; v < H; v++) {
            double gy = (v + 0.5) / MAP_STEP;
            int gj = (int)gy;
            float ay = (float)(gy - gj);
            const float *g0 = e->grid + 2 * (long)gj * gw, *g1 = g0 + 2 * gw;
            for (int i = 0; i < gw; i++) {
                rows[2 * i] = (g0[2 * i] + (g1[2 * i] - g0[2 * i]) * ay) * N;
                rows[2 * i + 1] = (g0[2 * i + 1] + (g1[2 * i + 1] - g0[2 * i + 1]) * ay) * N;
            }
            float *a = acc + (long)v * W;
            for (int u = 0; u < W; u++) {
                float gx = (u + 0.5f) / MAP_STEP;
                int gi = (int)gx;
                float ax = gx - gi;
                const float *rw = rows + 2 * gi;
                float fx = rw[0] + (rw[2] - rw[0]) * ax;
                float fy = rw[1] + (rw[3] - rw[1]) * ax;
                fx = fx < 0 ? 0 : fx > xmax ? xmax : fx;
                fy = fy < 0 ? 0 : fy > ymax ? ymax : fy;
                int x0 = (int)fx, y0 = (int)fy;
                float tx = fx - x0, ty = fy - y0;
                const uint16_t *c0 = B + (long)y0 * bw + x0, *c1 = c0 + bw;
                float top = c0[0] + (c0[1] - c0[0]) * tx;
                float bot = c1[0] + (c1[1] - c1[0]) * tx;
                a[u] += (top + (bot - top) * ty) * inv;
            }
        }
        return;
    }
    for (int v = 0; v < H; v++) {
        for (int j = 0; j < N; j++) {
            double gy = (v + (j + 0.5) / N) / MAP_STEP;
            int gj = (int)gy;
            float ay = (float)(gy - gj);
            const float *g0 = e->grid + 2 * (long)gj * gw, *g1 = g0 + 2 * gw;
            float *rw = rows + 2 * (long)j * gw;
            for (int i = 0; i < gw; i++) {
                float ix = g0[2 * i] + (g1[2 * i] - g0[2 * i]) * ay;
                float iy = g0[2 * i + 1] + (g1[2 * i + 1] - g0[2 * i + 1]) * ay;
                rw[2 * i] = (ix + 0.5f) * N - 0.5f;
                rw[2 * i + 1] = (iy + 0.5f) * N - 0.5f;
            }
        }
        float *a = acc + (long)v * W * C;

        for (int u = 0; u < W; u++) {
            float sum[3] = {0, 0, 0};
            for (int i = 0; i < N; i++) {
                float gx = (u + (i + 0.5f) / N) / MAP_STEP;
                int gi = (int)gx;
                float ax = gx - gi;
                for (int j = 0; j < N; j++) {
                    const float *rw = rows + 2 * ((long)j * gw + gi);
                    float fx = rw[0] + (rw[2] - rw[0]) * ax;
                    float fy = rw[1] + (rw[3] - rw[1]) * ax;
                    if (fx < 0) fx = 0;
                    if (fy < 0) fy = 0;
                    if (fx > xmax) fx = xmax;
                    if (fy > ymax) fy = ymax;
                    int x0 = (int)fx, y0 = (int)fy;
                    float tx = fx - x0, ty = fy - y0;
                    const uint8_t *c0 = col + ((long)y0 * bw + x0) * C, *c1 = c0 + (long)bw * C;
                    for (int k = 0; k < C; k++) {
                        float p = c0[k], q = c0[C + k], s2 = c1[k], t2 = c1[C + k];
                        sum[k] += (p + (q - p) * tx) * (1 - ty) + (s2 + (t2 - s2) * tx) * ty;
                    }
                }
            }
            for (int k = 0; k < C; k++)
                a[u * C + k] += sum[k] * inv;
        }
    }
}

/* Area (output pixels^2) of a tag's black square in the ideal pinhole image (where the
 * samples are counted); -1 when a corner is behind the camera. */
static double tag_area_px(const poise_camera *cam, const poise_render_tag *tag,
                          const poise_fk *fk) {
    poise_vec3 c[4];
    poise_tag_corners_world(tag, fk, c);
    double px[4][2], area = 0;
    for (int k = 0; k < 4; k++) {
        poise_vec3 p = poise_camera_to_cam(cam, c[k]);
        if (!(p.z > ZNEAR)) return -1;
        px[k][0] = cam->fx * p.x / p.z, px[k][1] = cam->fy * p.y / p.z;
    }
    for (int k = 0; k < 4; k++)
        area += px[k][0] * px[(k + 1) % 4][1] - px[(k + 1) % 4][0] * px[k][1];
    return 0.5 * fabs(area);
}

/* ---- noise ---- */

static inline uint64_t splitmix64(uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

/* Approximately standard normal (Irwin-Hall sum of four 16-bit uniforms), a pure
 * function of (seed, index). */
static inline float noise_at(uint64_t seed, uint64_t index) {
    uint64_t h = splitmix64(seed + index * 0xD1B54A32D192ED03ull);
    double s = (double)(h & 0xFFFF) + (double)((h >> 16) & 0xFFFF) + (double)((h >> 32) & 0xFFFF) +
               (double)(h >> 48);
    /* mean 2 * 65535, variance 4 * (65536^2 - 1) / 12 */
    return (float)((s - 2.0 * 65535.5) * (1.7320508075688772 / 65536.0));
}

/* ---- the frame ---- */

int poise_render_frame(poise_renderer *r, const poise_camera *cam,
                       const poise_render_subframe *subs, int nsub, uint64_t seed, uint8_t *pixels,
                       double *visible, poise_error *err) {
    if (poise_camera_validate(cam, err))
        return poise_error_prefix(err, "render: camera '%s'", cam->name);
    if (nsub < 1 || !subs) return poise_error_set(err, "render: need at least one sub-frame");
    for (int s = 0; s < nsub; s++) {
        const poise_render_subframe *sf = &subs[s];
        if (sf->body && !sf->pose)
            return poise_error_set(err, "render: sub-frame %d has a body but no pose", s);
        if (sf->ntags < 0 || (sf->ntags > 0 && !sf->tags) || sf->ntris < 0 ||
            (sf->ntris > 0 && !sf->tris))
            return poise_error_set(err, "render: sub-frame %d: bad tag or overlay arrays", s);
        if (sf->ntags > 65535)
            return poise_error_set(err, "render: %d tags: at most 65535", sf->ntags);
        for (int k = 0; k < sf->ntags; k++) {
            const poise_render_tag *t = &sf->tags[k];
            if (t->id < 0 || t->id >= r->ncodes)
                return poise_error_set(err, "render: tag %d: id %d outside the family (0..%d)", k,
                                       t->id, r->ncodes - 1);
            if (t->joint >= POISE_JOINT_COUNT || (t->joint >= 0 && !sf->body))
                return poise_error_set(err,
                                       "render: tag %d (id %d): joint %d needs a body in the "
                                       "sub-frame",
                                       k, t->id, t->joint);
            if (!(t->size > 0) || !(t->backing >= 0))
                return poise_error_set(err, "render: tag %d (id %d): size %g, backing %g", k, t->id,
                                       t->size, t->backing);
        }
    }
    if (prepare_camera(r, cam, err)) return -1;
    const int N = r->opt.supersample, W = cam->width, H = cam->height, C = r->opt.channels;
    long npix = (long)W * H * C;
    if (npix > r->accum_len) {
        free(r->accum);
        r->accum = malloc(sizeof(float) * npix);
        if (!r->accum) {
            r->accum_len = 0;
            return poise_error_set(err, "render: out of memory");
        }
        r->accum_len = npix;
    }
    memset(r->accum, 0, sizeof(float) * npix);
    const int centre = nsub / 2;
    const poise_render_subframe *cs = &subs[centre];
    if (cs->ntags > r->counts_cap) {
        free(r->counts);
        r->counts = malloc(sizeof *r->counts * cs->ntags);
        if (!r->counts) {
            r->counts_cap = 0;
            return poise_error_set(err, "render: out of memory");
        }
        r->counts_cap = cs->ntags;
    }
    if (cs->ntags > 0) memset(r->counts, 0, sizeof *r->counts * cs->ntags);

    draw_ctx d = {r, cam->fx * N, cam->fy * N, (cam->cx + 0.5 + r->mx0) * N - 0.5,
                  (cam->cy + 0.5 + r->my0) * N - 0.5};
    size_t ns = (size_t)r->bw * r->bh;
    poise_fk centre_fk;
    for (int s = 0; s < nsub; s++) {
        const poise_render_subframe *sf = &subs[s];
        int ids = s == centre && visible;
        memcpy(r->tgt.color, r->cc->background, ns * C);
        memset(r->tgt.invz, 0, ns * sizeof(float));
        r->tgt.id = ids ? r->idbuf : NULL;
        r->tgt.id_x0 = r->tgt.id_y0 = INT32_MAX, r->tgt.id_x1 = r->tgt.id_y1 = -1;
        if (r->opt.floor) draw_floor(&d, cam);
        poise_fk fk;
        if (sf->body) {
            if (ensure_body_meshes(r, sf->body, err)) return -1;
            poise_fk_compute(sf->body, sf->pose, &fk);
            draw_body(&d, cam, &fk);
        }
        if (s == centre && sf->body) centre_fk = fk;
        draw_tags(&d, cam, sf, sf->body ? &fk : NULL, ids);
        draw_overlays(&d, cam, sf);
        resolve(r, cam);
        if (ids) count_ids(r);
    }
    const float scale = (float)(r->opt.gain / nsub), sigma = (float)r->opt.noise_sigma;
    const uint64_t seed_mix = splitmix64(seed); /* decorrelates nearby seeds */
    for (long i = 0; i < npix; i++) {
        float v = r->accum[i] * scale;
        if (sigma > 0) v += sigma * noise_at(seed_mix, (uint64_t)i);
        pixels[i] = v <= 0 ? 0 : v >= 255 ? 255 : (uint8_t)(v + 0.5f);
    }
    if (visible) {
        for (int k = 0; k < cs->ntags; k++) {
            double area = tag_area_px(cam, &cs->tags[k], cs->body ? &centre_fk : NULL);
            double f = area > 0 ? r->counts[k] / (area * N * N) : 0;
            visible[k] = f < 0 ? 0 : f > 1 ? 1 : f;
        }
    }
    return 0;
}
