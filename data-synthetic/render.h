/* The software renderer for synthetic capture data and previews.
 *
 * What it draws, per frame, for one camera (poise/camera.h, distortion included):
 * - a checker floor on y = 0 and a background (vertical grey gradient by elevation);
 * - optionally the canonical body (poise/body.h) as shaded capsules, one or more per
 *   segment, sized from the body's proportions (poise_body_capsules);
 * - AprilTags (tag36h11 by default; bitmaps from the apriltag library's family tables)
 *   as textured quads on a white backing, attached to a joint or fixed in the world;
 * - optional unlit coloured triangles (overlays: COM dot, support polygon, grid).
 * Method: z-buffered triangles with perspective-correct attributes, rasterised at
 * N x N samples per output pixel into an ideal pinhole image (with a margin when the lens
 * distorts); without distortion each output pixel is the mean of its N x N samples, with
 * distortion the mean of N x N bilinear samples of the ideal image at the undistorted
 * positions of N x N points spread over the output pixel (inverse mapping; the lens map
 * is interpolated from a 4 px grid, < 0.001 px off), so the blur is the same everywhere.
 * Grey output computes that mean as one bilinear sample of the ideal image's N x N box
 * sums at the mapped pixel centre (equal while the lens scale across a pixel is ~1; 2.6x
 * faster: 61 ms CPU per 1280x720 2x frame).
 * Motion blur: the caller gives sub-frame states, which are rendered and averaged.
 * Sensor noise: approximately Gaussian (Irwin-Hall sum of four uniforms, |n| < 3.5 sigma),
 * from a counter-based generator: a pure function of (seed, pixel, channel).
 * Pixel convention of the truth (poise_tag_corners_px): the projection of the black
 * square's 3-D corners in OpenCV pixel-centre convention. The AprilTag 3.3 detector
 * reports these corners 0.5 px larger on both axes ((0,0) = top-left corner of the first
 * pixel): opencv = apriltag - 0.5 (measured in tests/unit/test_render_tags.c: +0.50 +-
 * 0.01 px; median corner error after the shift ~0.09 px).
 * Determinism: same inputs and seed -> identical bytes (no clock, no uninitialised
 * memory, single-threaded per renderer). Threads: a poise_renderer is used by one
 * thread at a time; create one per thread to render frames in parallel. No globals.
 *
 * Pixels: OpenCV pixel-centre convention (poise/camera.h). Units: metres, radians. */
#ifndef POISE_RENDER_H
#define POISE_RENDER_H

#include <stdint.h>

#include "poise/body.h"
#include "poise/camera.h"
#include "poise/error.h"
#include "poise/math.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- body geometry ---- */

/* A capsule (cylinder with hemispherical ends) rigidly attached to a joint: the
 * segment of points within `radius` of the line a-b, a and b in the joint's frame
 * (metres; in the rest pose joint frames are aligned with the world). */
typedef struct poise_capsule {
    int segment;     /* poise_segment it belongs to (several capsules may share one) */
    int joint;       /* poise_joint whose frame carries it */
    poise_vec3 a, b; /* axis end points, joint frame, metres */
    double radius;   /* metres */
} poise_capsule;

#define POISE_CAPSULE_MAX 32

/* The capsules the renderer draws for a body, sized from its proportions (bone lengths
 * and height): pelvis, abdomen and thorax as horizontal capsules, neck, head, collars,
 * upper arms, forearms, hands, thighs, shanks and feet (feet resting on the floor in
 * the rest pose). Writes at most POISE_CAPSULE_MAX and returns the count. Pure. */
int poise_body_capsules(const poise_body *body, poise_capsule out[POISE_CAPSULE_MAX]);

/* A tag pose on a capsule's surface (tag frame -> joint frame), for placing tags:
 * `along` in [0, 1] picks the point on the axis a + along (b - a); `around` (radians) the
 * direction about the axis, 0 = the joint frame's +Z side (the body's front in the rest
 * pose), positive turning towards +X (the body's left) (+Y side if the axis is along Z);
 * the tag centre lies on the surface plus `standoff` (metres, e.g. 0.002) along the
 * outward normal; the tag's +z points into the surface (the printed face looks out), its
 * +y (bitmap down) is the axis direction a->b turned by `roll` (radians) about the normal.
 * Pure. */
poise_xform poise_capsule_surface_pose(const poise_capsule *c, double along, double around,
                                       double roll, double standoff);

/* ---- tags ---- */

/* One AprilTag. Tag frame (same as apriltag's estimate_tag_pose): origin at the tag
 * centre, +x = bitmap column direction (right), +y = bitmap row direction (down), +z =
 * x cross y = into the tag; the printed face looks along -z and is visible only from
 * that side. The black square spans [-size/2, size/2]^2 in (x, y); white backing fills
 * [-(size/2 + backing), size/2 + backing]^2 behind it (it must be at least one code
 * cell, size / width_at_border, for the detector to find the tag). */
typedef struct poise_render_tag {
    int id;           /* code index in the family (0..ncodes-1) */
    int joint;        /* poise_joint carrying the tag, or -1 = fixed in the world */
    poise_xform pose; /* tag frame -> joint frame (or world when joint = -1) */
    double size;      /* side of the black square, metres */
    double backing;   /* white border beyond the black square on each side, metres */
} poise_render_tag;

/* The four corners of the black square in the tag frame, in AprilTag detection order
 * (the order of apriltag_detection_t.p for an upright tag; counter-clockwise as seen in
 * the image): (-s/2, +s/2), (+s/2, +s/2), (+s/2, -s/2), (-s/2, -s/2), z = 0, i.e.
 * bitmap bottom-left, bottom-right, top-right, top-left. */
void poise_tag_corners_local(double size, poise_vec3 out[4]);

/* World positions of a tag's corners (AprilTag order). fk: the body's world joint
 * frames (poise_fk_compute) when tag->joint >= 0; ignored (may be NULL) for world tags. */
void poise_tag_corners_world(const poise_render_tag *tag, const poise_fk *fk, poise_vec3 out[4]);

/* Projected corners (AprilTag order), OpenCV pixel-centre convention, distortion
 * included: exactly poise_camera_project of poise_tag_corners_world. This is the truth
 * the renderer's images match. Returns 0 if every corner is in front of the camera,
 * -1 otherwise. */
int poise_tag_corners_px(const poise_camera *cam, const poise_render_tag *tag, const poise_fk *fk,
                         double px[4][2]);

/* ---- overlays ---- */

/* An unlit triangle in world coordinates with a colour (drawn with the z-test like any
 * geometry; lift floor overlays ~1 mm above y = 0 to win against the floor). */
typedef struct poise_render_tri {
    poise_vec3 v[3];
    uint8_t rgb[3]; /* grey output uses the luma 0.299 R + 0.587 G + 0.114 B */
} poise_render_tri;

/* ---- the renderer ---- */

typedef struct poise_render_options {
    /* Samples per output pixel along each axis (N x N). 1 = aliased; 2 (default) is
     * what the capture tests use; 3-4 for stills. Cost grows as N^2. Range 1..8. */
    int supersample;
    /* Output channels: 1 = 8-bit grey (capture), 3 = packed RGB (previews). Default 1. */
    int channels;
    /* Draw the checker floor (y = 0). Default 1. */
    int floor;
    /* Floor checker cell side, metres. Default 0.5. */
    double floor_cell;
    /* Gaussian sensor noise standard deviation, grey levels (0..255 scale), added per
     * output pixel (per channel) before quantisation. Default 0. */
    double noise_sigma;
    /* Exposure gain applied to the shaded image before noise (1 = nominal; the tag's
     * white is ~225 and its black ~25 when facing the light). Default 1. */
    double gain;
    /* Direction TOWARDS the main light, world (normalised internally). Default
     * (0.3, 1, 0.5). Shading: albedo * (ambient + (1 - ambient) * max(0, n.l)). */
    poise_vec3 light;
    double ambient; /* default 0.45 */
    /* Body capsule colour (RGB, 0..255); grey output uses its luma. Default a light
     * clay (200, 170, 140). */
    uint8_t body_rgb[3];
    /* Tag family name: "tag36h11" (default), "tag25h9", "tag16h5", "tag36h10". */
    const char *family;
    /* Lathe resolution of capsules: segments around the axis (default 24). */
    int capsule_sides;
    /* 1: overlay triangles (poise_render_subframe.tris) are drawn over everything, without
     * the z-test (e.g. a support polygon under a foot); 0 (default): z-tested. */
    int overlays_on_top;
} poise_render_options;

/* Fills the defaults documented above. */
void poise_render_options_default(poise_render_options *opt);

/* What is in the world at one instant of the exposure. Everything is borrowed for the
 * duration of poise_render_frame only. */
typedef struct poise_render_subframe {
    const poise_body *body;       /* NULL: no figure (e.g. board-only frames) */
    const poise_pose *pose;       /* required when body is set */
    const poise_render_tag *tags; /* tags (on joints of body, or world-fixed) */
    int ntags;                    /* tags on joints need body != NULL */
    const poise_render_tri *tris; /* overlays, may be NULL */
    int ntris;
} poise_render_subframe;

typedef struct poise_renderer poise_renderer;

/* Creates a renderer (tag bitmaps of the family, scratch buffers grown on demand).
 * 0 on success; -1 with err for bad options or unknown family. */
int poise_renderer_create(const poise_render_options *opt, poise_renderer **out, poise_error *err);
void poise_renderer_destroy(poise_renderer *r); /* safe with NULL */

/* Renders one frame for `cam` into `pixels` (caller-owned, cam->width * cam->height *
 * channels bytes, rows top to bottom, stride width * channels).
 * subs[0..nsub-1] are the sub-frame states over the exposure (nsub >= 1; 1 = no motion
 * blur); their images are averaged with equal weight.
 * visible (may be NULL): receives, for each tag of the CENTRE sub-frame subs[nsub / 2]
 * (in its order), the fraction of its black square's area that is unoccluded and inside
 * the image, 0..1: ideal-image samples of the square that win the z-test and land inside
 * the output image, over the square's projected area in the ideal image. 0 when it faces
 * away or a corner is behind the camera. Only the black square counts: a tag whose
 * white border is cut can have visible ~1 and still be undetectable.
 * seed: the sensor noise seed (ignored when noise_sigma = 0); same inputs and seed ->
 * same bytes. Returns 0, or -1 with err (invalid camera, tag id out of range, joint tags
 * without a body, out of memory). */
int poise_render_frame(poise_renderer *r, const poise_camera *cam,
                       const poise_render_subframe *subs, int nsub, uint64_t seed, uint8_t *pixels,
                       double *visible, poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
