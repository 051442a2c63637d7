/* Foot contacts of a captured clip: which foot is planted on each frame, and
 * which foot supports the body (drives balance in the restyle, paper section 4:
 * "the dominant foot ... should be the foot that remains on the ground").
 *
 * Detection runs on poses of the canonical body (the fitted clip), per foot, from
 * its four monitor points (heel, ball inner/outer, toe; poise/body.h):
 *   height = the lowest monitor point's height above the floor;
 *   speed  = the smallest horizontal speed of the monitor points (central
 *            differences), so a rolling foot counts as still while its heel (at
 *            heel strike) or its toe (at toe-off) stays put.
 * A foot plants when height <= height_on and speed <= speed_on, and lifts when
 * height > height_off or speed > speed_off (hysteresis: thresholds "off" above
 * "on" keep noise from flickering the state). Afterwards gaps shorter than
 * min_frames inside a contact are filled and contacts shorter than min_frames
 * are dropped. The floor is estimated as the 5th percentile over frames of the
 * lower foot's height (clips do not always put the floor at y = 0), unless given.
 *
 * Support foot per frame: the previous support foot while it stays planted;
 * otherwise the other foot when it is planted; otherwise (both feet in the air)
 * unchanged. On the first frame with both feet planted, the one whose contact
 * lasts longer. docs/restyle.md explains the choice of thresholds.
 *
 * Units: metres, seconds. Ownership: poise_contacts owns its arrays (free with
 * poise_contacts_free). */
#ifndef POISE_CONTACTS_H
#define POISE_CONTACTS_H

#include "poise/body.h"
#include "poise/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct poise_contact_options {
    double height_on;  /* plant below this height above the floor, m; default 0.04 */
    double height_off; /* lift above this, m; default 0.07 */
    double speed_on;   /* plant below this horizontal speed, m/s; default 0.25 */
    double speed_off;  /* lift above this, m/s; default 0.45 */
    int min_frames;    /* shortest contact / gap kept, frames; default 3 */
    double floor_y;    /* floor height, m; NAN (default) = estimate from the clip */
} poise_contact_options;

void poise_contact_options_default(poise_contact_options *opt);

/* One contact phase: a foot planted over frames [first, last] (inclusive). */
typedef struct poise_contact_phase {
    int side; /* POISE_LEFT / POISE_RIGHT */
    int first, last;
} poise_contact_phase;

typedef struct poise_contacts {
    int nframes;
    unsigned char *planted; /* [frame * 2 + side]: 1 when that foot is planted */
    unsigned char *support; /* [frame]: the support (root) foot, POISE_LEFT/RIGHT */
    double floor_y;         /* the floor used, m */
    int nphases;
    poise_contact_phase *phases; /* in order of first frame, then side */
} poise_contacts;

/* Detects contacts over n >= 1 poses sampled every frame_time seconds. opt may be
 * NULL (defaults). Fails (err set, *out empty) on n < 1, frame_time <= 0 or
 * allocation failure. */
int poise_contacts_detect(const poise_body *body, const poise_pose *poses, int n, double frame_time,
                          const poise_contact_options *opt, poise_contacts *out, poise_error *err);

void poise_contacts_free(poise_contacts *c);

/* Slide of a contact phase: over the phase's frames, the largest horizontal
 * distance of a monitor point of the foot that is on the floor (at most `height`
 * above floor_y) from where it first touched down in the phase (metres). Points
 * off the floor (a heel rising at toe-off) do not count, so a foot rolling from
 * heel to toe does not slide. poses: the whole clip. */
double poise_contact_phase_slide(const poise_body *body, const poise_pose *poses,
                                 const poise_contact_phase *phase, double floor_y, double height);

#ifdef __cplusplus
}
#endif
#endif
