/* libFuzzer harness for rig files (poise_rig_parse, capture/poise/rig.h).
 *
 * Contract checked on every input: a failure names the input and leaves the rig
 * empty; a success has at least one camera, every camera passes
 * poise_camera_validate and has a unique name, and the point 1 m in front of
 * each camera (on its axis) projects to its principal point. */
#include <stdio.h>

#include "fuzz_util.h"
#include "poise/rig.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    char *text = fuzz_cstr(data, size);
    poise_rig rig;
    poise_error err;
    int rc = poise_rig_parse(text, "fuzz.json", &rig, &err);
    free(text);
    if (rc) {
        fuzz_check_error(&err, "fuzz.json");
        if (rig.ncameras || rig.cameras) abort();
        return 0;
    }
    if (rig.ncameras < 1 || !rig.cameras) abort();
    for (int i = 0; i < rig.ncameras; i++) {
        const poise_camera *c = &rig.cameras[i];
        if (poise_camera_validate(c, &err)) abort();
        for (int j = 0; j < i; j++)
            if (!strcmp(rig.cameras[j].name, c->name)) abort();
        /* world point at camera coordinates (0, 0, 1): centre + R^T e_z */
        poise_vec3 centre = poise_camera_centre(c);
        poise_vec3 ahead = {centre.x + c->R.m[6], centre.y + c->R.m[7], centre.z + c->R.m[8]};
        double px[2];
        if (poise_camera_project(c, ahead, px, NULL)) abort();
        /* R need only be a rotation to 1e-6 (poise_camera_validate), so the point
         * is on the axis to 1e-6 (1 + |t|) m: that many focal lengths of pixels */
        double tol = 4e-6 * (c->fx + c->fy) * (1 + fabs(c->t.x) + fabs(c->t.y) + fabs(c->t.z)) +
                     1e-6 * (1 + fabs(c->cx) + fabs(c->cy));
        if (fabs(px[0] - c->cx) > tol || fabs(px[1] - c->cy) > tol) abort();
    }
    poise_rig_free(&rig);
    if (rig.ncameras || rig.cameras) abort();
    return 0;
}
