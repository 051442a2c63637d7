/* libFuzzer harness for scene files (poise_scene_parse, data-synthetic/scene.h).
 *
 * The scene is named as if it lived in a directory that does not exist, so
 * relative "file", "layout" and "board" names cannot reach real files (absolute
 * ones still can; they fail or load like any user file). Contract checked on
 * every input: a failure names the input; a success has a motion, 1..16 valid
 * cameras, fps in 1..1000, a frame count >= 1, a motion whose poses at the
 * start, middle and end are finite, and frees cleanly. */
#include "fuzz_util.h"
#include "scene.h"

#define SCENE_NAME "/nonexistent-poise-fuzz/scene.json"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    poise_scene scene;
    poise_error err;
    if (poise_scene_parse((const char *)data, size, SCENE_NAME, &scene, &err)) {
        fuzz_check_error(&err, SCENE_NAME);
        return 0;
    }
    if (scene.rig.ncameras < 1 || scene.rig.ncameras > 16) abort();
    for (int i = 0; i < scene.rig.ncameras; i++)
        if (poise_camera_validate(&scene.rig.cameras[i], &err)) abort();
    if (!(scene.fps >= 1 && scene.fps <= 1000)) abort();
    if (poise_scene_frame_count(&scene) < 1) abort();
    if (scene.motion.nsegments < 1 && scene.motion.nposes < 1) abort();
    double duration = poise_motion_duration(&scene.motion);
    if (!(duration >= 0) || !isfinite(duration)) abort();
    for (int k = 0; k < 3; k++) {
        poise_pose pose;
        if (poise_motion_sample(&scene.motion, &scene.body, duration * k / 2, &pose, &err)) abort();
        double dofs[POISE_DOF_COUNT];
        poise_pose_to_dofs(&pose, dofs);
        for (int d = 0; d < POISE_DOF_COUNT; d++)
            if (!isfinite(dofs[d])) abort();
    }
    poise_scene_free(&scene);
    return 0;
}
