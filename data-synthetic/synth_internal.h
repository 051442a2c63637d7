/* Shared by synth.c and calib.c: parallel rendering of camera-frames and the
 * truth-corner CSV writer. Not a public interface. */
#ifndef POISE_SYNTH_INTERNAL_H
#define POISE_SYNTH_INTERNAL_H

#include <stdint.h>
#include <stdio.h>

#include "poise/camera.h"
#include "render.h"

/* One camera-frame to render: inputs borrowed, outputs owned by the caller. */
typedef struct synth_unit {
    const poise_camera *cam;
    const poise_render_subframe *subs;
    int nsub;
    uint64_t seed;
    uint8_t *pixels; /* cam->width * cam->height bytes */
    double *visible; /* ntags of the centre sub-frame, or NULL */
} synth_unit;

/* Renders units[0..n-1] on `nthreads` threads, renderers[k] for thread k (unit i
 * goes to thread i % nthreads: the result does not depend on the thread count).
 * 0 on success; the first failure's message in err. */
int synth_render_units(poise_renderer **renderers, int nthreads, synth_unit *units, int n,
                       poise_error *err);

/* Writes the truth-corner CSV header (comments + column line). */
void synth_corners_header(FILE *fp, const char *what, int ncameras, const poise_camera *cams,
                          int nframes);
/* One row per tag: corners via poise_tag_corners_px, margin = mean projected side,
 * `visible` from the renderer. */
void synth_corners_rows(FILE *fp, int frame, int camera, const poise_camera *cam,
                        const poise_render_tag *tags, int ntags, const poise_fk *fk,
                        const double *visible);

/* The renderer options a scene asks for. */
struct poise_scene;
void synth_render_options(const struct poise_scene *s, poise_render_options *ro);

/* Stream seed for (seed, frame, camera, purpose). */
uint64_t synth_seed(uint64_t seed, int frame, int camera, int purpose);

#endif
