/* Canonical-rig BVH motions for synthetic data: a scene may name a BVH on the
 * canonical rig as its motion. The rig itself (truth.bvh's layout, clip <->
 * poses, proportions from a clip) is core's: poise/canonical_bvh.h. */
#ifndef POISE_CANONICAL_MOTION_H
#define POISE_CANONICAL_MOTION_H

#include "motion.h"
#include "poise/body.h"
#include "poise/canonical_bvh.h"
#include "poise/clip.h"
#include "poise/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Reads a canonical-rig BVH (poise_canonical_poses) as a recorded motion
 * (poise_motion.poses, its frame time). The body's proportions are not
 * changed: the clip's joint rotations and root path are played on `body`. */
int poise_canonical_motion_load(const char *path, const poise_body *body, poise_motion *out,
                                poise_error *err);

/* Older names of core's functions, kept for callers outside data-synthetic
 * (tools/cmd_fit.c, tools/cmd_eval.c, tests); new code calls core directly. */
static inline int poise_canonical_clip_from_poses(const poise_body *body, const poise_pose *poses,
                                                  int n, double frame_time, poise_clip *clip,
                                                  poise_error *err) {
    return poise_canonical_clip(body, poses, n, frame_time, POISE_UNIT_CM, clip, err);
}
static inline int poise_canonical_poses_from_clip(const poise_clip *clip, poise_pose *out,
                                                  poise_error *err) {
    return poise_canonical_poses(clip, out, err);
}
static inline int poise_canonical_body_from_clip(const poise_clip *clip, poise_body *body,
                                                 poise_error *err) {
    return poise_canonical_body(clip, body, err);
}

#ifdef __cplusplus
}
#endif
#endif
