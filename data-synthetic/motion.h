/* Motions for synthetic sequences: built-in procedural generators on the
 * canonical body, and recorded canonical-rig poses.
 *
 * A motion is a list of segments played one after another. Each built-in segment
 * describes the feet (planted, or swinging between planted placements), the
 * pelvis height and heading, a desired ground projection of the centre of mass
 * and the upper-body joint angles; every sample is then solved so that
 * - the feet are exactly where the plan puts them (analytic 6-DOF leg inverse
 *   kinematics: hip 3, knee 1, ankle 2 DOFs reach any reachable foot pose), so
 *   planted feet do not slide, and
 * - the whole-body COM projects onto the planned point (quasi-static balance:
 *   the pelvis shifts horizontally until it does, within 0.1 mm), which moves over
 *   the stance foot before a foot lifts.
 * Offsets fade in and out with C1-smooth envelopes so segments join without jumps.
 *
 * Built-in kinds (world frame: Y up, the body starts at the origin facing +Z):
 *   idle   weight shifts side to side and front to back, breathing, head looks
 *          around, small arm drift; feet stay planted.
 *   reach  one arm (side) reaches forward and up to about shoulder height while
 *          the trunk flexes and turns towards it, then returns.
 *   crouch the pelvis lowers (amplitude 1 = 0.24 m) with the trunk leaning forward
 *          and the arms forward for balance, then rises.
 *   step   the leading foot (side) steps forward by `length`, weight transfers, the
 *          other foot joins it: the body ends `length` further ahead.
 *   turn   two pivot steps turn the body in place by `angle` (positive = to the
 *          left, counter-clockwise seen from above).
 *   rom    range of motion, the warm-up a capture session starts with so the
 *          subject calibration sees every joint move: from the neutral stance
 *          (its first 1 % is within 0.6 deg of it), arms (shoulders, elbows,
 *          wrists, collars), then trunk, neck and head, then each leg lifted in
 *          turn (hip, knee, ankle) with the weight over the other foot. Default
 *          duration 10 s; amplitude scales every range.
 * All functions are pure; poses are in poise_pose form (poise/body.h). */
#ifndef POISE_MOTION_H
#define POISE_MOTION_H

#include "poise/body.h"
#include "poise/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum poise_motion_kind {
    POISE_MOTION_IDLE = 0,
    POISE_MOTION_REACH,
    POISE_MOTION_CROUCH,
    POISE_MOTION_STEP,
    POISE_MOTION_TURN,
    POISE_MOTION_ROM,
    POISE_MOTION_KIND_COUNT
} poise_motion_kind;

/* "idle", "reach", "crouch", "step", "turn", "rom". */
const char *poise_motion_kind_name(int kind);
int poise_motion_kind_from_name(const char *name); /* -1 if unknown */

typedef struct poise_motion_segment {
    int kind;         /* poise_motion_kind */
    double duration;  /* seconds, > 0 */
    double amplitude; /* scale of the movement, 1 = nominal (idle, reach, crouch, rom) */
    int side;         /* POISE_LEFT or POISE_RIGHT: reaching arm, leading foot */
    double length;    /* step length, metres (step) */
    double angle;     /* turn angle, radians, + = left (turn) */
} poise_motion_segment;

/* Defaults for a kind: duration 3 s (rom: 10 s), amplitude 1, side left,
 * length 0.35 m, angle 60 deg. */
void poise_motion_segment_default(poise_motion_segment *seg, int kind);

/* A motion: built-in segments, or (when poses != NULL) recorded poses sampled at
 * frame_time, interpolated linearly (root position) and by slerp (rotations). */
typedef struct poise_motion {
    int nsegments;
    poise_motion_segment *segments; /* owned */
    poise_pose *poses;              /* owned; recorded motion, or NULL */
    int nposes;
    double frame_time; /* seconds per recorded pose */
} poise_motion;

/* Total duration in seconds (recorded: (nposes - 1) * frame_time). */
double poise_motion_duration(const poise_motion *m);

/* The pose at time t (seconds; clamped to [0, duration]). Deterministic. Returns 0;
 * -1 with err when the motion is empty. */
int poise_motion_sample(const poise_motion *m, const poise_body *body, double t, poise_pose *out,
                        poise_error *err);

void poise_motion_free(poise_motion *m);

#ifdef __cplusplus
}
#endif
#endif
