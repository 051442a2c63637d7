/* Internal to the renderer (data-synthetic/render.c): triangle rasterisation into a
 * supersampled ideal (pinhole) buffer. Samples sit at integer buffer coordinates; a
 * triangle covers a sample when all three edge functions are positive (top-left rule on
 * ties). Depth: 1/z (camera z, metres), larger is nearer, strict test (the first drawn
 * wins ties). Not a public API. */
#ifndef POISE_RASTER_H
#define POISE_RASTER_H

#include <stdint.h>

typedef struct raster_target {
    int w, h, channels;
    uint8_t *color; /* w * h * channels */
    float *invz;    /* w * h, 0 = empty (infinitely far) */
    uint16_t *id;   /* w * h, tag index + 1 of the winning sample, 0 = none */
    /* Bounding box of the triangles drawn with a non-zero id (raster_triangle grows it;
     * empty when id_x0 > id_x1): the caller scans and clears only this region. */
    int id_x0, id_y0, id_x1, id_y1;
} raster_target;

/* A projected vertex: buffer position, 1/z, and attributes. For perspective-correct
 * attributes a[] holds attribute * (1/z); for affine ones (Gouraud shade) the value. */
typedef struct raster_vert {
    double x, y, iz;
    double a[2];
} raster_vert;

typedef enum raster_kind {
    RASTER_FLAT,   /* constant colour */
    RASTER_SHADED, /* colour * a[0] (affine intensity) */
    RASTER_TAG,    /* a = (s, t) / z in bitmap cells: nearest texel, black/white * shade */
    RASTER_FLOOR   /* a = (X, Z) / z world metres: checker * shade */
} raster_kind;

typedef struct raster_material {
    raster_kind kind;
    float rgb[3];              /* FLAT / SHADED base colour, 0..255 */
    float shade;               /* TAG / FLOOR flat lighting factor */
    const uint8_t *tex;        /* TAG: bitmap, tex_w x tex_w, 0 = black, else white */
    int tex_w, tex_lo, tex_hi; /* black square spans cells [tex_lo, tex_hi) */
    float ink[3], paper[3];    /* TAG / FLOOR: the two albedo colours, 0..255 */
    double cell;               /* FLOOR checker cell, metres */
    uint16_t id;               /* written to the id buffer (0 for non-tag geometry) */
    int on_top;                /* 1: no depth test, depth not written (overlays) */
    /* Filled by raster_triangle: luma of rgb, ink, paper for grey targets. */
    float g_rgb, g_ink, g_paper;
} raster_material;

/* Rasterises one triangle. cull = 1 draws it only when it faces the camera, for meshes
 * wound counter-clockwise about their outward normals (seen from outside, in buffer
 * coordinates with y down, such a face has negative signed area); 0 draws both sides.
 * When t->id is set every written sample also gets m->id (0 for non-tag geometry). */
void raster_triangle(raster_target *t, const raster_vert v[3], const raster_material *m, int cull);

#endif
