/* Test helper for the client tests: writes a canonical-rig BVH (the 48-DOF body
 * of core/poise/body.h as data-synthetic/canonical_motion.h lays it out) with a
 * motion that exercises every DOF, so the clients read our own rig too.
 *
 *   canonical_rig OUT.bvh
 *
 * Body 1.75 m; 60 frames at 30 fps. Every rotational DOF sweeps a sinusoid over
 * 80% of its joint range (a different frequency and phase per DOF, so no two
 * move together); the root walks 1.2 m along +Z, bobs, yaws 90 degrees and
 * rolls/pitches a little. Deterministic. Exit 0, or 1 with a message. */
#include <math.h>
#include <stdio.h>

#include "canonical_motion.h"
#include "poise/body.h"
#include "poise/bvh.h"

#define NFRAMES 60

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: canonical_rig OUT.bvh\n");
        return 1;
    }
    poise_error err;
    poise_body body;
    if (poise_body_init(&body, 1.75, &err)) {
        fprintf(stderr, "canonical_rig: %s\n", err.message);
        return 1;
    }
    poise_pose poses[NFRAMES]; /* 23 kB */
    for (int f = 0; f < NFRAMES; f++) {
        double s = (double)f / (NFRAMES - 1); /* 0..1 over the clip */
        double dofs[POISE_DOF_COUNT];
        poise_pose rest;
        poise_pose_rest(&body, &rest);
        dofs[0] = 0.05 * sin(2 * POISE_PI * s);
        dofs[1] = rest.root_pos.y + 0.03 * sin(4 * POISE_PI * s);
        dofs[2] = 1.2 * s;
        /* Root rotation vector: mostly yaw. */
        dofs[3] = 0.1 * sin(2 * POISE_PI * s);
        dofs[4] = 0.5 * POISE_PI * s;
        dofs[5] = 0.08 * cos(2 * POISE_PI * s);
        for (int d = 6; d < POISE_DOF_COUNT; d++) {
            double lo, hi;
            poise_dof_limits(d, &lo, &hi);
            double mid = 0.5 * (lo + hi), half = 0.4 * (hi - lo);
            dofs[d] = mid + half * sin(2 * POISE_PI * (1 + d % 3) * s + 0.7 * d);
        }
        poise_pose_from_dofs(&poses[f], dofs);
    }
    poise_clip clip;
    if (poise_canonical_clip_from_poses(&body, poses, NFRAMES, 1.0 / 30, &clip, &err) ||
        poise_bvh_write(argv[1], &clip, NULL, &err)) {
        fprintf(stderr, "canonical_rig: %s\n", err.message);
        return 1;
    }
    poise_clip_free(&clip);
    return 0;
}
