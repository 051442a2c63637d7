/* Triangle rasterisation for the renderer (see raster.h). */
#include "raster.h"

#include <math.h>

/* Floor for |v| < 2^30 without calling floor(). */
static inline int fast_floor(double v) {
    int i = (int)v;
    return i - (v < i);
}

static inline uint8_t to_u8(float v) {
    if (v <= 0) return 0;
    if (v >= 255) return 255;
    return (uint8_t)(v + 0.5f);
}

static inline void store(raster_target *t, long idx, const float rgb[3]) {
    if (t->channels == 1) {
        t->color[idx] = to_u8(0.299f * rgb[0] + 0.587f * rgb[1] + 0.114f * rgb[2]);
    } else {
        uint8_t *c = t->color + 3 * idx;
        c[0] = to_u8(rgb[0]), c[1] = to_u8(rgb[1]), c[2] = to_u8(rgb[2]);
    }
}

typedef struct plane {
    double a, b, c; /* value = a x + b y + c */
} plane;

/* The plane through three (x, y, value) points; det = twice the signed area. */
static plane plane_fit(const raster_vert v[3], const double val[3], double det) {
    double dx1 = v[1].x - v[0].x, dy1 = v[1].y - v[0].y;
    double dx2 = v[2].x - v[0].x, dy2 = v[2].y - v[0].y;
    double d1 = val[1] - val[0], d2 = val[2] - val[0];
    plane p;
    p.a = (d1 * dy2 - d2 * dy1) / det;
    p.b = (d2 * dx1 - d1 * dx2) / det;
    p.c = val[0] - p.a * v[0].x - p.b * v[0].y;
    return p;
}

static inline float luma(const float c[3]) {
    return 0.299f * c[0] + 0.587f * c[1] + 0.114f * c[2];
}

void raster_triangle(raster_target *t, const raster_vert vin[3], const raster_material *min,
                     int cull) {
    raster_material mat = *min;
    const raster_material *m = &mat;
    mat.g_rgb = luma(min->rgb), mat.g_ink = luma(min->ink), mat.g_paper = luma(min->paper);
    raster_vert v[3] = {vin[0], vin[1], vin[2]};
    double area = (v[1].x - v[0].x) * (v[2].y - v[0].y) - (v[2].x - v[0].x) * (v[1].y - v[0].y);
    if (!(fabs(area) > 1e-12)) return;
    if (area > 0) {
        if (cull) return; /* back face: meshes wind counter-clockwise about outward normals */
    } else {
        raster_vert tmp = v[1];
        v[1] = v[2], v[2] = tmp;
        area = -area;
    }
    double minx = fmin(v[0].x, fmin(v[1].x, v[2].x)), maxx = fmax(v[0].x, fmax(v[1].x, v[2].x));
    double miny = fmin(v[0].y, fmin(v[1].y, v[2].y)), maxy = fmax(v[0].y, fmax(v[1].y, v[2].y));
    int x0 = minx < 0 ? 0 : (int)ceil(minx), x1 = maxx > t->w - 1 ? t->w - 1 : (int)floor(maxx);
    int y0 = miny < 0 ? 0 : (int)ceil(miny), y1 = maxy > t->h - 1 ? t->h - 1 : (int)floor(maxy);
    if (x0 > x1 || y0 > y1) return;
    if (t->id && m->id) {
        if (x0 < t->id_x0) t->id_x0 = x0;
        if (y0 < t->id_y0) t->id_y0 = y0;
        if (x1 > t->id_x1) t->id_x1 = x1;
        if (y1 > t->id_y1) t->id_y1 = y1;
    }

    /* Edge i runs from v[i] to v[i+1]; inside: E > 0, or E == 0 on "owned" edges. */
    double A[3], B[3], C[3];
    int own[3];
    for (int i = 0; i < 3; i++) {
        const raster_vert *p = &v[i], *q = &v[(i + 1) % 3];
        double dx = q->x - p->x, dy = q->y - p->y;
        A[i] = -dy, B[i] = dx, C[i] = -dx * p->y + dy * p->x;
        own[i] = dy > 0 || (dy == 0 && dx < 0);
    }
    double iz[3] = {v[0].iz, v[1].iz, v[2].iz};
    double a0[3] = {v[0].a[0], v[1].a[0], v[2].a[0]};
    double a1[3] = {v[0].a[1], v[1].a[1], v[2].a[1]};
    plane pz = plane_fit(v, iz, area), p0 = plane_fit(v, a0, area), p1 = plane_fit(v, a1, area);

    const int nch = t->channels;
    for (int y = y0; y <= y1; y++) {
        /* Exact span of covered samples on this row: edge i is linear in x, so it bounds
         * x from one side at x* = -(B y + C) / A. Adjacent triangles compute the same x*
         * for a shared edge (negation is exact), so the owned-edge rule stays watertight. */
        int xa = x0, xb = x1, empty = 0;
        for (int i = 0; i < 3; i++) {
            double k = B[i] * y + C[i];
            if (A[i] > 0) {
                double xs = -k / A[i];
                if (xs >= xb + 1) {
                    empty = 1;
                    break;
                }
                if (xs >= xa) {
                    int lo = own[i] ? (int)ceil(xs) : (int)floor(xs) + 1;
                    if (lo > xa) xa = lo;
                }
            } else if (A[i] < 0) {
                double xs = -k / A[i];
                if (xs < xa - 1) {
                    empty = 1;
                    break;
                }
                if (xs <= xb) {
                    int hi = own[i] ? (int)floor(xs) : (int)ceil(xs) - 1;
                    if (hi < xb) xb = hi;
                }
            } else if (k < 0 || (k == 0 && !own[i])) {
                empty = 1;
                break;
            }
        }
        if (empty || xa > xb) continue;
        long row = (long)y * t->w;
        double z = pz.a * xa + pz.b * y + pz.c;
        double q0 = p0.a * xa + p0.b * y + p0.c, q1 = p1.a * xa + p1.b * y + p1.c;
        for (int x = xa; x <= xb; x++, z += pz.a, q0 += p0.a, q1 += p1.a) {
            long idx = row + x;
            if (!m->on_top) {
                if (!(z > t->invz[idx])) continue;
                t->invz[idx] = (float)z;
            }
            if (t->id) t->id[idx] = m->id;
            const float *c;
            float s, g;
            float rgb[3];
            switch (m->kind) {
            case RASTER_FLAT:
                c = m->rgb, s = 1, g = m->g_rgb;
                break;
            case RASTER_SHADED:
                c = m->rgb, s = (float)q0, g = m->g_rgb;
                break;
            case RASTER_TAG: {
                double w = 1.0 / z;
                int cs = fast_floor(q0 * w), ct = fast_floor(q1 * w);
                if (cs < m->tex_lo) cs = m->tex_lo;
                if (cs >= m->tex_hi) cs = m->tex_hi - 1;
                if (ct < m->tex_lo) ct = m->tex_lo;
                if (ct >= m->tex_hi) ct = m->tex_hi - 1;
                int white = m->tex[ct * m->tex_w + cs];
                c = white ? m->paper : m->ink, s = m->shade, g = white ? m->g_paper : m->g_ink;
                break;
            }
            case RASTER_FLOOR:
            default: {
                double w = 1.0 / (z * m->cell);
                int cx = fast_floor(q0 * w), cz = fast_floor(q1 * w);
                int light = (cx + cz) & 1;
                c = light ? m->paper : m->ink, s = m->shade, g = light ? m->g_paper : m->g_ink;
                break;
            }
            }
            if (nch == 1) {
                t->color[idx] = to_u8(s * g);
            } else {
                rgb[0] = c[0] * s, rgb[1] = c[1] * s, rgb[2] = c[2] * s;
                store(t, idx, rgb);
            }
        }
    }
}
