/* The canonical BVH rig: poses of the canonical body (poise/body.h) as a clip and
 * back.
 *
 * Rig: the joints of body.h in its order, named as poise_joint_name ("pelvis",
 * "abdomen", ...), with End Sites head_top (under head), hand_l / hand_r (under
 * the wrists) and toe_l / toe_r (under the ankles), each written right after its
 * parent joint's chain. Only the pelvis carries position channels
 * (Xposition Yposition Zposition, then its rotations). Every joint has the
 * rotation channels "Zrotation Xrotation Yrotation" (R = Rz Rx Ry, DESIGN.md);
 * axes a joint lacks (collar X, ankle Y, elbow/knee Y and Z) are written as 0, so
 * every tool sees one uniform rig (data-synthetic's truth.bvh is written with
 * it). OFFSETs are the body's rest offsets. Lengths in the clip's unit
 * (centimetres by default, the common BVH convention), angles in degrees. On
 * reading, rotations are projected onto each joint's DOFs. */
#ifndef POISE_CANONICAL_BVH_H
#define POISE_CANONICAL_BVH_H

#include "poise/body.h"
#include "poise/clip.h"
#include "poise/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Builds the canonical clip of nframes poses (frame_time seconds per frame,
 * lengths in unit). clip receives a new clip (free with poise_clip_free). Root
 * Euler angles are kept continuous across frames. 0 on success. */
int poise_canonical_clip(const poise_body *body, const poise_pose *poses, int nframes,
                         double frame_time, poise_unit unit, poise_clip *clip, poise_error *err);

/* Reads poses back from a clip of the canonical rig (any channel order per joint
 * is accepted; joints are found by name). poses must hold clip->nframes entries.
 * Fails naming the first missing joint when the clip is not canonical. */
int poise_canonical_poses(const poise_clip *clip, poise_pose *poses, poise_error *err);

/* The body's proportions from a canonical-rig clip: offset[] from the joints'
 * OFFSETs and end_offset[] from the End Sites under their parent joints
 * (whatever their names; an absent End Site keeps poise_body_init's), in metres
 * via the clip's unit. A root OFFSET of 0 0 0 (what poise_bvh_write writes: the
 * root's position is in its channels) puts the rest root where the left toe
 * End Site touches the floor (y = 0), as poise_body_init's rest stance does.
 * Height from the rest pose; everything else (foot monitor points, mass) as
 * poise_body_init of that height; mass model updated. Fails naming the first
 * missing joint, or when the rest height is not a human height. */
int poise_canonical_body(const poise_clip *clip, poise_body *body, poise_error *err);

/* Convenience: poise_canonical_clip in centimetres + poise_bvh_write (atomic). */
int poise_canonical_bvh_write(const char *path, const poise_body *body, const poise_pose *poses,
                              int nframes, double frame_time, poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
