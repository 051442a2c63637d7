/* Bundle adjustment for calibration (private to capture/calib*.c): intrinsics
 * (fx fy cx cy k1 k2 p1 p2 k3) and poses of every camera refined together with the
 * board pose of every view slot, over every corner of every view, Huber loss.
 *
 * Parameters: per camera 15 (9 intrinsics, then the pose ref -> camera as a rotation
 * update w, R <- exp([w]x) R, and t <- t + dt); per slot 6 (board -> ref, same
 * update). Camera 0's pose is the reference frame and held at the identity. The slot
 * poses are eliminated (Schur complement), so the system solved per step is dense of
 * size 15 x ncams: small for any realistic rig. */
#ifndef POISE_CALIB_BUNDLE_H
#define POISE_CALIB_BUNDLE_H

#include "poise/calib.h"

typedef struct calib_pose {
    poise_mat3 R;
    poise_vec3 t;
} calib_pose;

/* One view of one slot by one camera. */
typedef struct calib_bundle_obs {
    int cam, slot;
    const poise_calib_view *view;
} calib_bundle_obs;

enum { CALIB_FX, CALIB_FY, CALIB_CX, CALIB_CY, CALIB_K1, CALIB_K2, CALIB_P1, CALIB_P2, CALIB_K3 };

typedef struct calib_bundle {
    int ncams, nslots, nobs;
    poise_camera *cams;          /* intrinsics, refined in place (R, t ignored) */
    calib_pose *cam_pose;        /* ref -> camera c, [0] held at the identity */
    calib_pose *slot_pose;       /* board -> ref per slot */
    const calib_bundle_obs *obs; /* sorted by slot */
    const unsigned *free_mask;   /* per camera: bit CALIB_* set = that intrinsic is free */
    int fix_aspect;              /* fy / fx held at its initial value */
    double huber_px;             /* Huber threshold on the residual norm (px) */
    int max_iterations;
} calib_bundle;

/* Levenberg-Marquardt until the cost stops decreasing (relative change < 1e-10) or
 * max_iterations. Returns the iterations done, -1 when out of memory (the problem is
 * left at its last accepted state). */
int calib_bundle_refine(calib_bundle *b);

/* Pose helpers shared by calib.c. */
calib_pose calib_pose_identity(void);
calib_pose calib_pose_mul(calib_pose a, calib_pose b); /* apply b, then a */
calib_pose calib_pose_inv(calib_pose a);

#endif
