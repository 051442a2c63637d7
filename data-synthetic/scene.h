/* Scene files: everything `poise synth` needs to make a synthetic capture.
 *
 * JSON; every key is optional unless marked (required); unknown keys, wrong
 * types, out-of-range values, a missing motion and impossible cameras are errors
 * "<file>:<line>:<col>: <what was expected>". Relative file names are relative to
 * the scene file's directory. Full schema with examples: docs/synthetic-data.md.
 *
 *   {
 *     "name": "studio4",              text for reports
 *     "seed": 7,                      default seed (poise synth --seed overrides)
 *     "fps": 30,                      frames per second (1..1000)
 *     "frames": 90,                   frame count (--frames overrides); default:
 *                                     the motion's duration * fps + 1
 *     "body": {
 *       "height": 1.68,               standing height, metres (poise_body_init)
 *       "bones": {"thigh_l": 0.41},   absolute bone lengths, metres (poise_bone_name)
 *       "scale": {"forearm_r": 1.05}  bone length factors applied after "bones"
 *     },
 *     "motion": [                     (required) segments played in order, or one
 *       {"type": "idle", "duration": 3, "amplitude": 1},          object
 *       {"type": "reach", "side": "right"},
 *       {"type": "crouch"}, {"type": "step", "length": 0.35},
 *       {"type": "turn", "angle_deg": 60}
 *     ],                              or {"type": "bvh", "file": "clip.bvh"}
 *     "tags": {
 *       "layout": "default",          "default" (the built-in 24-tag suit) or a
 *                                     layout file (data-synthetic/layout.h)
 *       "first_id": 0, "size_scale": 1.0,   (built-in suit only)
 *       "perturb": {"position": 0.015, "roll_deg": 4, "tilt_deg": 2}
 *     },
 *     "cameras": [                    (required, 1..16)
 *       {"name": "cam0", "width": 1280, "height": 720,
 *        "fx": 1000, "fy": 1000,      or "hfov_deg": 60 (then fx = fy)
 *        "cx": 639.5, "cy": 359.5,    default: the image centre
 *        "dist": [k1, k2, p1, p2, k3],default: zeros
 *        "position": [0, 1.4, 3.2], "look_at": [0, 0.9, 0], "up": [0, 1, 0]}
 *     ],
 *     "render": {"supersample": 2, "noise": 1.0, "blur_subframes": 1,
 *                "shutter": 0.5, "quality": 95, "floor": true, "gain": 1.0},
 *     "calibration": {"enabled": true, "frames": 40,
 *                     "board": "../boards/aprilgrid_5x7.json",
 *                     "floor_board": "../boards/floor_6x8.json"}
 *   }
 *
 * A camera is impossible (an error) when its intrinsics are not usable
 * (poise_camera_validate), its position equals look_at, up is parallel to the
 * view direction, or the performer's standing centre (0, 0.9 * height, 0) does
 * not project inside its image. */
#ifndef POISE_SCENE_H
#define POISE_SCENE_H

#include <stdint.h>

#include "layout.h"
#include "motion.h"
#include "poise/body.h"
#include "poise/error.h"
#include "poise/rig.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct poise_scene_render {
    int supersample;    /* samples per pixel per axis, 1..8 (default 2) */
    double noise;       /* sensor noise sigma, grey levels (default 0) */
    int blur_subframes; /* sub-frames averaged per frame, 1 = no motion blur (default 1) */
    double shutter;     /* exposure as a fraction of the frame interval, 0..1 (default 0.5) */
    int quality;        /* MJPG quality 1..100 (default 95) */
    int floor;          /* draw the floor (default 1) */
    double gain;        /* exposure gain (default 1) */
} poise_scene_render;

typedef struct poise_scene_calibration {
    int enabled;       /* write calibration sequences (default 1) */
    int frames;        /* frames per intrinsics sequence (default 40) */
    char *board;       /* board file path, resolved (owned); NULL = built-in 5x7 grid */
    char *floor_board; /* floor board file, resolved (owned); NULL = built-in 6x8 grid */
} poise_scene_calibration;

typedef struct poise_scene {
    char *path;    /* the scene file (owned) */
    char name[64]; /* "name" or the file's base name */
    uint64_t seed;
    double fps;
    int frames; /* 0 = from the motion's duration */
    poise_body body;
    poise_motion motion;
    char *layout_path; /* resolved layout file (owned), NULL = built-in suit */
    int first_id;
    double size_scale;
    poise_perturb_options perturb;
    poise_rig rig; /* the true cameras (owned) */
    poise_scene_render render;
    poise_scene_calibration calibration;
} poise_scene;

/* Reads a scene file (and a BVH motion it names). 0 on success; on failure *scene
 * is empty and err is "<file>:<line>:<col>: <what>". */
int poise_scene_load(const char *path, poise_scene *scene, poise_error *err);
/* Same from memory; `name` is used in messages and relative paths are resolved
 * against its directory. */
int poise_scene_parse(const char *text, size_t len, const char *name, poise_scene *scene,
                      poise_error *err);
void poise_scene_free(poise_scene *scene);

/* Frame count to generate: scene->frames, or duration * fps + 1 (at least 1). */
int poise_scene_frame_count(const poise_scene *scene);

#ifdef __cplusplus
}
#endif
#endif
