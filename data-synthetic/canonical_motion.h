/* Canonical-rig clips <-> poses of the canonical body, for synthetic data: the
 * truth.bvh that `poise synth` writes and the BVH motions a scene may name.
 *
 * The canonical rig as written here (DESIGN.md "Canonical body"): joints in
 * poise_joint order with End Sites after head, wrists and ankles; `pelvis` has
 * "Xposition Yposition Zposition Zrotation Xrotation Yrotation", every other joint
 * "Zrotation Xrotation Yrotation" (axes a joint lacks stay 0); OFFSETs are the
 * body's rest offsets; unit centimetres; numbers written so they read back
 * exactly (poise_bvh_write's default). Reading accepts any canonical-rig BVH whose
 * joints carry the canonical names (extra joints are ignored, a missing one is an
 * error); rotations are projected onto each joint's DOFs. */
#ifndef POISE_CANONICAL_MOTION_H
#define POISE_CANONICAL_MOTION_H

#include "motion.h"
#include "poise/body.h"
#include "poise/clip.h"
#include "poise/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Builds the canonical-rig clip of a pose sequence (n >= 1 poses, frame_time s). */
int poise_canonical_clip_from_poses(const poise_body *body, const poise_pose *poses, int n,
                                    double frame_time, poise_clip *clip, poise_error *err);

/* Poses of every frame of a canonical-rig clip (out has clip->nframes entries). */
int poise_canonical_poses_from_clip(const poise_clip *clip, poise_pose *out, poise_error *err);

/* Sets body->offset / end_offset from the clip's OFFSETs (metres) and the height
 * from the rest pose; the rest is poise_body_init(height). */
int poise_canonical_body_from_clip(const poise_clip *clip, poise_body *body, poise_error *err);

/* Reads a canonical-rig BVH as a recorded motion (poise_motion.poses). The body's
 * proportions are not changed: the clip's joint rotations and root path are
 * played on `body`. */
int poise_canonical_motion_load(const char *path, const poise_body *body, poise_motion *out,
                                poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
