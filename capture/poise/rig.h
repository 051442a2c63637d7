/* Multi-camera rig files (JSON, DESIGN.md "Conventions"):
 *
 *   {"cameras": [{"name": "cam0", "width": 1280, "height": 720,
 *                 "fx": 900, "fy": 900, "cx": 639.5, "cy": 359.5,
 *                 "dist": [k1, k2, p1, p2, k3],
 *                 "R": [9 numbers, row-major], "t": [3 numbers]}, ...]}
 *
 * x_cam = R x_world + t (OpenCV convention, metres); pixels in OpenCV pixel-centre
 * convention (see poise/camera.h). All keys are required; unknown keys are errors (a
 * typo must not silently become a default). */
#ifndef POISE_RIG_H
#define POISE_RIG_H

#include "poise/camera.h"
#include "poise/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct poise_rig {
    int ncameras;
    poise_camera *cameras; /* ncameras entries, owned; free with poise_rig_free */
} poise_rig;

/* Reads a rig file. 0 on success. On failure *rig is empty and err says
 * "<path>:<line>:<column>: <what was expected>" for syntax, unknown keys, wrong types,
 * missing keys, R not a rotation, impossible intrinsics (poise_camera_validate), empty
 * camera list or duplicate camera names. */
int poise_rig_load(const char *path, poise_rig *rig, poise_error *err);

/* Same from text in memory; `source` names it in messages (e.g. the file name). */
int poise_rig_parse(const char *text, const char *source, poise_rig *rig, poise_error *err);

/* Writes a rig file atomically (temp + rename), numbers with 17 significant digits so a
 * round trip is exact. Validates every camera first. 0 on success. */
int poise_rig_save(const char *path, const poise_rig *rig, poise_error *err);

/* Allocates a rig of n zeroed cameras (n >= 0). 0 on success, -1 out of memory. */
int poise_rig_alloc(poise_rig *rig, int n, poise_error *err);

/* Frees the cameras and zeroes the struct (safe on a zeroed rig). */
void poise_rig_free(poise_rig *rig);

#ifdef __cplusplus
}
#endif
#endif
