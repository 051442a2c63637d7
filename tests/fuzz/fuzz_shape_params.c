/* libFuzzer harness for low-level parameter files (poise_shape_params_parse,
 * core/poise/shape_solver.h), read over the defaults as `poise pose --params`
 * does.
 *
 * Contract checked on every input: a failure names the input and leaves the
 * parameters untouched; a success
 * - writes itself as JSON (poise_shape_params_to_json) that parses back to
 *   parameters writing the same JSON again;
 * - when poise_shape_params_check accepts it, solves (poise_shape_solve) without
 *   crashing, and a successful solve gives a finite pose. */
#include <jansson.h>

#include "fuzz_util.h"
#include "poise/shape_solver.h"

static poise_body params_body;
static poise_shape_params params_defaults;

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc, (void)argv;
    if (poise_body_init(&params_body, 1.75, NULL)) abort();
    poise_shape_params_default(&params_body, &params_defaults);
    return 0;
}

static char *params_dump(const poise_shape_params *p) {
    json_t *j = poise_shape_params_to_json(p);
    if (!j) abort();
    char *s = json_dumps(j, JSON_SORT_KEYS | JSON_COMPACT);
    json_decref(j);
    if (!s) abort();
    return s;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    char *text = fuzz_cstr(data, size);
    poise_shape_params p;
    memcpy(&p, &params_defaults, sizeof p);
    poise_error err;
    int rc = poise_shape_params_parse(text, "fuzz.json", &p, &err);
    free(text);
    if (rc) {
        fuzz_check_error(&err, "fuzz.json");
        if (memcmp(&p, &params_defaults, sizeof p)) abort();
        return 0;
    }
    char *json = params_dump(&p);
    poise_shape_params back = params_defaults;
    if (poise_shape_params_parse(json, "fuzz-roundtrip", &back, &err)) abort();
    char *again = params_dump(&back);
    if (strcmp(json, again)) abort();
    free(json);
    free(again);

    if (poise_shape_params_check(&params_body, &p, &err)) return 0;
    poise_shape_result res;
    if (poise_shape_solve(&params_body, &p, NULL, &res, &err)) return 0;
    double dofs[POISE_DOF_COUNT];
    poise_pose_to_dofs(&res.pose, dofs);
    for (int d = 0; d < POISE_DOF_COUNT; d++)
        if (!isfinite(dofs[d])) abort();
    return 0;
}
