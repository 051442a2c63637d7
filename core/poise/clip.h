/* Clips: a skeleton of any rig plus its motion, as a BVH file holds them.
 *
 * A clip is the format-neutral in-memory form of motion capture data. Values are
 * kept in the file's own unit (see unit_scale_m) and rotations in degrees, exactly
 * as read, so that re-export is lossless; helpers convert to metres/radians.
 *
 * Semantics (these match Blender's and three.js's readers):
 * - Each joint has an OFFSET (its rest translation in the parent frame) and 0..6
 *   channels in file order. Rotation channels compose in the order listed:
 *   "Zrotation Xrotation Yrotation" means R = Rz * Rx * Ry.
 * - Position channels REPLACE the offset on every joint (root or not): the local
 *   translation is the channel values for the axes present and the OFFSET value for
 *   axes without a channel.
 * - End Sites are stored as joints with is_end_site = 1, no channels, named
 *   "<parent>_end" unless a name was given.
 * - local(joint) = T(translation) * R(rotations); world(joint) = world(parent) * local.
 * Ownership: a poise_clip owns every array in it; free with poise_clip_free. */
#ifndef POISE_CLIP_H
#define POISE_CLIP_H

#include "poise/error.h"
#include "poise/math.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum poise_channel {
    POISE_CH_XPOS = 0,
    POISE_CH_YPOS = 1,
    POISE_CH_ZPOS = 2,
    POISE_CH_XROT = 3,
    POISE_CH_YROT = 4,
    POISE_CH_ZROT = 5
} poise_channel;

typedef struct poise_clip_joint {
    char *name;       /* owned; may contain ':' or spaces */
    int parent;       /* index of the parent joint, -1 for the root */
    int is_end_site;  /* 1 for an End Site (no channels, no children) */
    double offset[3]; /* OFFSET, file units */
    int nchannels;    /* 0..6 */
    poise_channel channels[6];
    int first_channel; /* column of channels[0] in a motion row */
} poise_clip_joint;

/* Length units a BVH may be written in. */
typedef enum poise_unit {
    POISE_UNIT_M = 0,
    POISE_UNIT_CM,
    POISE_UNIT_MM,
    POISE_UNIT_INCH,
    POISE_UNIT_CMU, /* CMU mocap units: 1 unit = 0.0254 / 0.45 m = 0.056444 m (an inch
                       scaled by 1/0.45, mocap.cs.cmu.edu FAQ; usually rounded to 0.0564;
                       the exact value is what the bundled scaled_131_01.bvh used) */
    POISE_UNIT_COUNT
} poise_unit;

typedef struct poise_clip {
    int njoints; /* joints in file order, parents before children, end sites included */
    poise_clip_joint *joints;
    int nchannels; /* values per frame */
    int nframes;
    double frame_time; /* seconds per frame */
    double *motion;    /* nframes * nchannels values, row-major; file units / degrees */
    poise_unit unit;   /* the unit the values are in */
    int unit_detected; /* 1: guessed from the skeleton's size; 0: set by the caller */
    char **warnings;   /* non-fatal problems found while reading (owned) */
    int nwarnings;
} poise_clip;

/* Metres per unit (POISE_UNIT_CMU is 0.0254 / 0.45 = 0.056444). */
double poise_unit_scale_m(poise_unit unit);
/* Short name: "m", "cm", "mm", "in", "cmu". */
const char *poise_unit_name(poise_unit unit);
/* Parses a unit name ("m", "cm", "mm", "in"/"inch", "cmu"); 0 on success. */
int poise_unit_parse(const char *name, poise_unit *unit, poise_error *err);

/* Size of the skeleton in file units, the measure unit detection uses: the median,
 * over up to 33 evenly spaced frames (first and last included; the rest pose when
 * the clip has no frames), of the largest side of the axis-aligned bounding box of
 * every joint and End Site. Frames rather than the rest pose because rest poses
 * are often not standing T-poses (Bandai's zero-rotation pose, CMU's offset hips);
 * the largest side so that Z-up files measure the same; a top joint with a single
 * child joint (a placement dummy such as Bandai's joint_Root, left at the origin while
 * the body walks away) is left out. Multiply by poise_unit_scale_m(clip->unit) for
 * metres. Returns 0 for an empty clip. (Added for unit detection and `poise info`.) */
double poise_clip_height(const poise_clip *clip);

/* Guesses the unit from poise_clip_height: the unit whose implied height is
 * closest to 1.7 m in log ratio. For a human 1.2-2.1 m tall this is exact (the
 * five units' plausible bands do not overlap; boundaries between neighbours at
 * 7.2 (m|cmu), 44.9 (cmu|in), 107 (in|cm) and 538 (cm|mm) file units).
 * A clip with no extent gives POISE_UNIT_CM. Does not modify the clip. */
poise_unit poise_clip_guess_unit(const poise_clip *clip);

/* Empty clip: no joints, no frames, unit cm, frame_time 1/30 s. */
void poise_clip_init(poise_clip *clip);
void poise_clip_free(poise_clip *clip);
/* Deep copy; 0 on success. */
int poise_clip_copy(poise_clip *dst, const poise_clip *src, poise_error *err);

/* Index of the joint with this exact name, or -1. */
int poise_clip_find_joint(const poise_clip *clip, const char *name);

/* Local transform of joint j at frame f (f = -1: rest pose, i.e. OFFSET and zero
 * rotation), translation in metres. */
poise_xform poise_clip_local(const poise_clip *clip, int frame, int j);

/* World transform of every joint at frame f (f = -1: rest pose), translations in
 * metres (file units * unit scale). out has clip->njoints entries. */
void poise_clip_world(const poise_clip *clip, int frame, poise_xform *out);

/* Keeps frames [first, last] (inclusive, 0-based); 0 on success; on failure the
 * clip is unchanged and err names the valid range. */
int poise_clip_trim(poise_clip *clip, int first, int last, poise_error *err);

/* Rescales every length in the clip to another unit (offsets and position
 * channels); world positions in metres are unchanged. Clears unit_detected when
 * the unit changes (the caller chose it); a no-op for the clip's own unit. */
void poise_clip_set_unit(poise_clip *clip, poise_unit unit);

/* Appends a warning to clip->warnings (printf-style). */
void poise_clip_warn(poise_clip *clip, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

#ifdef __cplusplus
}
#endif
#endif
