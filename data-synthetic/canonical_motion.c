/* Canonical-rig BVH motions for scenes (canonical_motion.h). */
#include "canonical_motion.h"

#include <stdlib.h>
#include <string.h>

#include "poise/bvh.h"

int poise_canonical_motion_load(const char *path, const poise_body *body, poise_motion *out,
                                poise_error *err) {
    (void)body;
    memset(out, 0, sizeof *out);
    poise_clip clip;
    if (poise_bvh_read(path, NULL, &clip, err)) return -1;
    if (clip.nframes < 1) {
        poise_clip_free(&clip);
        return poise_error_set(err, "%s: the clip has no frames", path);
    }
    out->poses = malloc(sizeof *out->poses * (size_t)clip.nframes);
    if (!out->poses) {
        poise_clip_free(&clip);
        return poise_error_set(err, "%s: out of memory", path);
    }
    if (poise_canonical_poses(&clip, out->poses, err)) {
        poise_error_prefix(err, "%s", path);
        poise_clip_free(&clip);
        poise_motion_free(out);
        return -1;
    }
    out->nposes = clip.nframes;
    out->frame_time = clip.frame_time;
    poise_clip_free(&clip);
    return 0;
}
