/* Calibration sequences for `poise calibrate` (written by `poise synth`).
 *
 * Into <dir>/calib/:
 *   board.json              the intrinsics board (capture/poise/board.h format)
 *   <camera>.avi            per camera: the board moved through the whole view
 *                           (scene calibration.frames frames of a 150-pose design:
 *                           a 5 x 3 grid of positions reaching the image corners and
 *                           edges, each facing the camera and tilted 45 deg up, down,
 *                           left and right, at 0.75 and 1.15 x the distance where
 *                           the board spans 40% of the image width; calib.c), board
 *                           only, floor in the background
 *   intrinsics_corners.csv  truth corners of those videos (track format + visible;
 *                           frame = index in the camera's video)
 *   floor_board.json        the floor board
 *   floor_<camera>.png      one still per camera of the floor board lying face up at
 *                           the world origin, all cameras at the same instant
 *   floor_corners.csv       truth corners of the stills (frame 0)
 *   floor_pose.json         {"R": [9], "t": [3]}: world = R * board + t for the floor
 *                           board (board frame of board.h; R maps board x -> world
 *                           X, board y -> world Z, board z -> world -Y; t puts the
 *                           board's centre at the world origin, 5 mm above the floor)
 * The true cameras are ../rig.json. Board files default to the built-in boards
 * (5 x 7 tags of 6 cm, ids from 200; floor 6 x 8 tags of 15 cm, ids from 300). */
#ifndef POISE_CALIB_H
#define POISE_CALIB_H

#include <stdint.h>

#include "poise/error.h"
#include "render.h"
#include "scene.h"
#include "synth.h"

#ifdef __cplusplus
extern "C" {
#endif

int poise_synth_calibration(const poise_scene *scene, const char *dir, uint64_t seed,
                            poise_renderer **renderers, int nthreads,
                            const poise_synth_options *opt, poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
