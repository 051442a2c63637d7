/* Benchmark: camera-frames per second of `poise synth` on studio4 (4 cameras
 * 1280x720, 2x supersampling) on 2 threads, rendering + MJPG encoding + truth
 * corners, calibration off. Usage: bench_synth [SCENE.json] [FRAMES] [OUT_DIR].
 * Prints one line: "synth studio4: N camera-frames in S s: R camera-frames/s". */
#include <stdio.h>
#include <stdlib.h>

#include "scene.h"
#include "synth.h"

int main(int argc, char **argv) {
    const char *scene_path = argc > 1 ? argv[1] : "data-synthetic/scenes/studio4.json";
    int frames = argc > 2 ? atoi(argv[2]) : 30;
    const char *out = argc > 3 ? argv[3] : "bench-synth-out";
    poise_scene scene;
    poise_error err;
    if (poise_scene_load(scene_path, &scene, &err)) {
        fprintf(stderr, "bench_synth: %s\n", err.message);
        return 1;
    }
    poise_synth_options opt;
    poise_synth_options_default(&opt);
    opt.frames = frames > 0 ? frames : 30;
    opt.threads = 2;
    opt.calibration = 0;
    poise_synth_report rep;
    int rc = poise_synth_run(&scene, out, &opt, &rep, &err);
    if (rc) {
        fprintf(stderr, "bench_synth: %s\n", err.message);
    } else {
        printf("synth %s: %ld camera-frames (%dx%d, supersample %d, %d threads) in %.2f s: %.1f "
               "camera-frames/s\n",
               scene.name, rep.camera_frames, scene.rig.cameras[0].width,
               scene.rig.cameras[0].height, scene.render.supersample, opt.threads,
               rep.render_seconds, rep.camera_frames / rep.render_seconds);
    }
    poise_scene_free(&scene);
    return rc ? 1 : 0;
}
