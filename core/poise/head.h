/* Head, analytic (paper section 5.4): look at a world point with a head/eye
 * weight. Writes the neck X/Y/Z and head X/Y/Z of a pose. Allocation-free.
 *
 * Rest is the head as the torso left it: the neck and head angles already in
 * the pose (the spine classes set neck/head X and Z). Let f0 be the head's
 * forward axis (+Z of the head frame) in that rest, d the direction from the
 * head joint to the gaze point. Weight w in [0, 1] turns the forward axis
 * along the great circle from f0 to d by w times the angle between them, so
 * the remaining gaze angle is exactly (1 - w) * angle(f0, d): w = 0 keeps the
 * rest, w = 1 aims +Z of the head frame exactly at the point (the line from
 * the head joint along +Z passes through it). The head is kept upright: its
 * +Y stays in the plane of the new forward axis and the rest +Y (view-matrix
 * construction), so no roll is added.
 *
 * Split: the world rotation from rest to the aimed head is shared between
 * the neck (neck_share of it, by slerp) and the head (the rest); the head part
 * is then recomputed from where the neck actually put the head joint, so the
 * aim is exact even though turning the neck moves the head.
 *
 * Look-around range: measured in the rest head frame, the yaw (about its +Y)
 * and elevation that the neck and head can add to their rest angles with this
 * split before a Y or X limit is hit (116.7 deg of yaw each way from a
 * straight neck with the default split; elevation capped at 60 deg). A point
 * within the range is aimed at as above. A point outside is pulled into the
 * range continuously: over the sector behind the head the aimed yaw swings
 * from one limit to the other (straight behind: the middle of the range),
 * past the elevation limit the elevation is clamped and the yaw fades to 0
 * toward the rest up/down axis. So the neck and head angles are continuous
 * functions of the gaze point and of the rest frame all the way round (no
 * flip from one shoulder to the other, which would make the body's COM jump
 * under a balance search): a sweep of the point round the body in 1 deg steps
 * moves no neck/head DOF by more than about 3 deg per step (test_head). Both
 * joints are still clamped to poise_dof_limits as a guard (mixed yaw + pitch
 * near the range's corner); the remaining error is reported. */
#ifndef POISE_HEAD_H
#define POISE_HEAD_H

#include "poise/body.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct poise_head_options {
    double neck_share; /* fraction of the turn taken by the neck, [0, 1]; default
                          0.4 (the upper cervical joints do most head yaw) */
} poise_head_options;

void poise_head_options_default(poise_head_options *opt);

typedef struct poise_head_result {
    double rest_angle;  /* angle between the rest forward axis and the gaze
                           direction, rad */
    double gaze_error;  /* angle between the achieved forward axis and the
                           gaze direction, rad: (1 - w) * rest_angle when no
                           limit was hit */
    double limit_error; /* angle between the achieved and the requested
                           (w-blended) forward axis, rad: 0 unless clamped or
                           out of range */
    int clamped;        /* number of neck/head DOFs clamped to their limits */
    int out_of_range;   /* 1: the point is outside the look-around range and the
                           aim was pulled into it (gaze_error then exceeds
                           (1 - w) * rest_angle) */
} poise_head_result;

/* chest = world frame of the chest joint (the neck's parent) for the current
 * torso; pose holds the rest neck/head angles on entry and the solution on
 * return. A gaze point at the head joint leaves the pose unchanged. opt and res
 * may be NULL. */
void poise_head_look_at(const poise_body *body, const poise_xform *chest, poise_vec3 point,
                        double weight, const poise_head_options *opt, poise_pose *pose,
                        poise_head_result *res);

#ifdef __cplusplus
}
#endif
#endif
