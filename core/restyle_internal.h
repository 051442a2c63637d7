/* Internals shared by core/restyle*.c (not installed; not part of the API). */
#ifndef POISE_RESTYLE_INTERNAL_H
#define POISE_RESTYLE_INTERNAL_H

#include <stdio.h>

#include "poise/restyle.h"

#define RS_MAX_REACH POISE_EDIT_MAX_REACH
/* Half-width of the cross-fade across a support switch, frames. */
#define RS_SWITCH_HALF 4
#define RS_MAX_GAZE (POISE_EDIT_MAX_GAZE + POISE_EDIT_MAX_LAYERS)

typedef struct rs_reach {
    int side;
    poise_vec3 target;
    double weight, swivel;
} rs_reach;

typedef struct rs_gaze {
    poise_vec3 point;
    double weight;
} rs_gaze;

/* What the edit asks of one frame, on top of the base pose. */
typedef struct rs_frame {
    int active;
    double dang[POISE_ANGLE_COUNT]; /* added to the base angles (torso, arms) */
    double pelvis[3], knee[2];      /* added to the read-back lower body */
    double duv[2];                  /* balance target shift in the feet frame */
    poise_vec2 shift;               /* world (x, z) COM shift, m */
    double swivel[2];
    int nreach;
    rs_reach reach[RS_MAX_REACH];
    int ngaze;
    rs_gaze gaze[RS_MAX_GAZE];
} rs_frame;

/* Exaggeration read-back of one frame: parameter minus reference, as offsets. */
typedef struct rs_readback {
    double dang[POISE_ANGLE_COUNT]; /* explained torso DOFs minus the reference's */
    double pelvis[3], knee[2];
    poise_vec2 com_shift; /* world (x, z): COM offset from the support centre minus ref */
    double swivel[2];
} rs_readback;

typedef struct rs_ctx {
    const poise_body *body;
    const poise_pose *base;
    int n;
    double frame_time;
    const poise_edit *edit;
    poise_restyle_options opt;
    const poise_contacts *contacts;
    poise_vec2 *base_com;  /* [frame] captured COM (x, z) */
    rs_readback *readback; /* [frame], NULL without exaggeration */
    int *switch_at;        /* [frame] support-switch cross-fade (see restyle.c) */
} rs_ctx;

/* Warm start carried from frame to frame. */
typedef struct rs_warm {
    int valid, root;
    double delta[2]; /* solution offsets minus the base's read-back offsets */
    double J[4];
    long evals;
} rs_warm;

int rs_edit_check(const poise_edit *e, poise_error *err);
poise_vec3 rs_point(const poise_point *p, const poise_fk *base_fk, int frame);
void rs_heading(const poise_pose *pose, poise_vec3 *ex, poise_vec3 *ez);
void rs_arm_local(const poise_body *b, const poise_pose *pose, int side, poise_vec3 *wrist,
                  double *swivel);
/* Fills c->readback (n entries, allocated by the caller) and the stats;
 * -1 on allocation failure. */
int rs_readback_compute(rs_ctx *c, poise_readback_stats *stats);
/* Report figures of a finished restyle. */
void rs_metrics(const rs_ctx *c, poise_restyle_result *res);

#endif
