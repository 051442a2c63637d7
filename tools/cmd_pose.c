/* poise pose: one pose of the canonical body from the neutral stance, shaped by a
 * shape set (built-in or a JSON file) or a low-level parameter file, with balance,
 * wrist targets and gaze; written as a one-frame canonical BVH. */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "poise/atomic_file.h"
#include "poise/canonical_bvh.h"
#include "poise/shape_set.h"
#include "poise/shape_solver.h"

static const char pose_help[] =
    "usage: poise pose [--set NAME [--intensity X] | --shape FILE.json] [--params FILE.json]\n"
    "                  [--object x,y,z] [--reach left=x,y,z] [--reach right=x,y,z]\n"
    "                  [--gaze x,y,z [--gaze-weight W]] [--balance u,v] [--height H]\n"
    "                  [--perturb S [--seed N]] -o POSE.bvh [--report R.json]\n"
    "\n"
    "Solves one pose with the body shape solver of Neff & Fiume (\"Methods for\n"
    "Exploring Expressive Stance\"): feet held where the neutral stance puts them,\n"
    "the centre of mass balanced over a point of the support polygon, the torso\n"
    "shaped by spine classes and amplitudes, arms reaching for wrist targets, the\n"
    "head looking at a gaze point. Without options it is the neutral stance.\n"
    "\n"
    "World frame (metres): Y up, floor y = 0, the character faces +Z, +X is its\n"
    "left; its feet are around the origin.\n"
    "\n"
    "shape:\n"
    "  --set NAME         a built-in shape set (poise sets lists them: posture,\n"
    "                     beauty-line, recoil, strong-recoil, interest, interest-c)\n"
    "  --intensity X      how strongly (default 1; each set has its range, e.g.\n"
    "                     posture -1.5..1.5: -1 hunched, 0 relaxed, +1 over-erect)\n"
    "  --shape FILE.json  a shape set of your own (docs/shape-sets.md, examples in\n"
    "                     docs/examples/); takes --intensity like --set\n"
    "  --params FILE.json every low-level parameter directly (docs/shape-solver.md);\n"
    "                     a set, if given, is added on top\n"
    "  --object x,y,z     what the character reacts to (recoil leans away from it,\n"
    "                     interest toward it, the head watches it)\n"
    "  --perturb S        vary the pose slightly: each shape value moves by up to\n"
    "  --seed N           S x (|value| + a small floor), reproducibly for a seed\n"
    "constraints:\n"
    "  --reach left=x,y,z   put the left (or right) wrist on a point; the torso\n"
    "  --reach right=x,y,z  bends as far as the reach needs; out-of-reach points get\n"
    "                       the closest reach and are flagged in the report\n"
    "  --gaze x,y,z         look at a point; --gaze-weight W in [0, 1] (default 1)\n"
    "                       blends the head from rest (0, eyes only) to full aim\n"
    "  --balance u,v        where the COM projects, in the feet frame: u from the\n"
    "                       dominant (right) foot 0 to the other 1, v from the heels\n"
    "                       0 to the toes 1 (default: the neutral stance's own point)\n"
    "  --height H           body height in metres (default 1.75)\n"
    "output:\n"
    "  -o, --output POSE.bvh  canonical-rig BVH, one frame, centimetres (written to a\n"
    "                         temporary file and renamed)\n"
    "  --report R.json        what was achieved: com_xz, com_target_xz, com_error_m,\n"
    "                         inside_support, feet_drift_m, reach.left/right (target,\n"
    "                         error_m, reachable), iterations, objective, solve_us,\n"
    "                         params (every parameter by name, with the states)\n"
    "\n"
    "examples:\n"
    "  poise pose --set posture --intensity -1 -o hunched.bvh\n"
    "  poise pose --set recoil --intensity 1.2 --object 0.5,1.4,0.6 -o recoil.bvh\n"
    "  poise pose --set beauty-line --reach right=-0.3,1.15,0.55 -o reach.bvh --report r.json\n"
    "\n"
    "Exit status 0 on success; on failure one line 'poise: error: ...' on stderr\n"
    "and a non-zero status; no output file is written then.\n";

typedef struct pose_args {
    const char *set, *shape, *params, *out, *report;
    double intensity;
    int has_intensity;
    int has_object;
    double object[3];
    int reach[2];
    double reach_at[2][3];
    int has_gaze;
    double gaze[3], gaze_weight;
    int has_gaze_weight;
    int has_balance;
    double balance[2];
    double height;
    double perturb;
    long seed;
} pose_args;

static int need(int i, int argc, char **argv) {
    if (i + 1 >= argc) {
        cli_fail("%s needs a value (poise pose --help)", argv[i]);
        return -1;
    }
    return 0;
}

static int parse_args(int argc, char **argv, pose_args *a) {
    memset(a, 0, sizeof *a);
    a->intensity = 1.0;
    a->height = 1.75;
    a->gaze_weight = 1.0;
    for (int i = 1; i < argc; i++) {
        const char *o = argv[i];
        if (cli_is_help(o)) {
            fputs(pose_help, stdout);
            return 1;
        }
        if (!strcmp(o, "--set") || !strcmp(o, "--shape") || !strcmp(o, "--params") ||
            !strcmp(o, "-o") || !strcmp(o, "--output") || !strcmp(o, "--report")) {
            if (need(i, argc, argv)) return -1;
            const char *v = argv[++i];
            if (!strcmp(o, "--set"))
                a->set = v;
            else if (!strcmp(o, "--shape"))
                a->shape = v;
            else if (!strcmp(o, "--params"))
                a->params = v;
            else if (!strcmp(o, "--report"))
                a->report = v;
            else
                a->out = v;
        } else if (!strcmp(o, "--intensity")) {
            if (need(i, argc, argv) || cli_parse_double(o, argv[++i], &a->intensity)) return -1;
            a->has_intensity = 1;
        } else if (!strcmp(o, "--object")) {
            if (need(i, argc, argv) || cli_parse_vec3(o, argv[++i], a->object)) return -1;
            a->has_object = 1;
        } else if (!strcmp(o, "--gaze")) {
            if (need(i, argc, argv) || cli_parse_vec3(o, argv[++i], a->gaze)) return -1;
            a->has_gaze = 1;
        } else if (!strcmp(o, "--gaze-weight")) {
            if (need(i, argc, argv) || cli_parse_double(o, argv[++i], &a->gaze_weight)) return -1;
            a->has_gaze_weight = 1;
        } else if (!strcmp(o, "--height")) {
            if (need(i, argc, argv) || cli_parse_double(o, argv[++i], &a->height)) return -1;
        } else if (!strcmp(o, "--perturb")) {
            if (need(i, argc, argv) || cli_parse_double(o, argv[++i], &a->perturb)) return -1;
        } else if (!strcmp(o, "--seed")) {
            if (need(i, argc, argv) || cli_parse_int(o, argv[++i], 0, 2147483647L, &a->seed))
                return -1;
        } else if (!strcmp(o, "--balance")) {
            if (need(i, argc, argv)) return -1;
            const char *v = argv[++i];
            char *end;
            a->balance[0] = strtod(v, &end);
            if (end == v || *end != ',')
                return cli_fail("--balance: expected u,v (two numbers), got '%s'", v), -1;
            const char *w = end + 1;
            a->balance[1] = strtod(w, &end);
            if (end == w || *end || !isfinite(a->balance[0]) || !isfinite(a->balance[1]))
                return cli_fail("--balance: expected u,v (two numbers), got '%s'", v), -1;
            a->has_balance = 1;
        } else if (!strcmp(o, "--reach")) {
            if (need(i, argc, argv)) return -1;
            const char *v = argv[++i];
            int side = !strncmp(v, "left=", 5) ? 0 : !strncmp(v, "right=", 6) ? 1 : -1;
            if (side < 0)
                return cli_fail("--reach: expected left=x,y,z or right=x,y,z, got '%s'", v), -1;
            if (cli_parse_vec3("--reach", v + (side ? 6 : 5), a->reach_at[side])) return -1;
            a->reach[side] = 1;
        } else {
            return cli_fail("pose: unknown option '%s' (poise pose --help)", o), -1;
        }
    }
    if (!a->out) return cli_fail("pose: -o POSE.bvh is required (poise pose --help)"), -1;
    if (a->set && a->shape) return cli_fail("pose: give --set or --shape, not both"), -1;
    if (a->has_intensity && !a->set && !a->shape)
        return cli_fail("pose: --intensity needs --set NAME or --shape FILE.json"), -1;
    if (a->has_gaze_weight && !a->has_gaze)
        return cli_fail("pose: --gaze-weight needs --gaze x,y,z"), -1;
    return 0;
}

static json_t *v3(poise_vec3 v) {
    return json_pack("[fff]", v.x, v.y, v.z);
}

static json_t *reach_json(const poise_shape_result *r, int s) {
    if (!r->reach[s].active)
        return json_pack("{s:b,s:n,s:f,s:b}", "active", 0, "target", "error_m", 0.0, "reachable",
                         1);
    return json_pack("{s:b,s:o,s:f,s:b,s:o,s:f,s:f}", "active", 1, "target", v3(r->reach[s].target),
                     "error_m", r->reach[s].error_m, "reachable", r->reach[s].reachable, "wrist",
                     v3(r->reach[s].wrist), "shoulder_target_m", r->reach[s].shoulder_target_m,
                     "max_reach_m", r->reach[s].max_reach_m);
}

static const char *const stop_names[] = {"zero", "stalled", "max-iterations", "max-evaluations"};

static int write_report(const char *path, const poise_shape_params *p, const poise_shape_result *r,
                        const poise_shape_set *set, double intensity, const poise_shape_vector *vec,
                        poise_error *err) {
    json_t *o = json_object();
    json_object_set_new(o, "com_xz", json_pack("[ff]", r->com_xz.x, r->com_xz.y));
    json_object_set_new(o, "com_target_xz",
                        json_pack("[ff]", r->com_target_xz.x, r->com_target_xz.y));
    json_object_set_new(o, "com_error_m", json_real(r->com_error_m));
    json_object_set_new(o, "com", v3(r->com));
    json_object_set_new(o, "inside_support", json_boolean(r->inside_support));
    json_object_set_new(o, "target_inside_support", json_boolean(r->target_inside_support));
    json_object_set_new(o, "support_distance_m", json_real(r->support_distance_m));
    json_object_set_new(o, "balance_converged", json_boolean(r->balance_converged));
    json_object_set_new(o, "feet_drift_m", json_real(r->feet_drift_m));
    json_object_set_new(
        o, "reach", json_pack("{s:o,s:o}", "left", reach_json(r, 0), "right", reach_json(r, 1)));
    json_object_set_new(o, "gaze",
                        r->gaze_active
                            ? json_pack("{s:o,s:f,s:f,s:b}", "point", v3(p->gaze_point), "weight",
                                        p->head_weight, "error_deg", r->gaze_error / POISE_DEG,
                                        "out_of_range", r->head.out_of_range)
                            : json_null());
    json_object_set_new(o, "iterations", json_integer(r->iterations));
    json_object_set_new(o, "rounds", json_integer(r->rounds));
    json_object_set_new(o, "objective", json_real(r->objective));
    json_object_set_new(o, "stop", json_string(stop_names[r->stop]));
    json_object_set_new(o, "objective_evals", json_integer(r->objective_evals));
    json_object_set_new(o, "pose_evals", json_integer(r->pose_evals));
    json_object_set_new(o, "balance_evals", json_integer(r->balance_evals));
    json_object_set_new(o, "solve_us", json_real(r->solve_us));
    json_t *amps = json_object();
    for (int i = 0; i < POISE_AMP_COUNT; i++)
        json_object_set_new(amps, poise_amp_name(i), json_real(r->amp[i]));
    json_object_set_new(o, "amplitudes", amps);
    json_object_set_new(o, "ankle_offset",
                        json_pack("[ff]", r->ankle_offset[0], r->ankle_offset[1]));
    json_object_set_new(
        o, "lower_body",
        json_pack("{s:f,s:b,s:b,s:f,s:b}", "pelvis_error", r->lower_body.pelvis_error,
                  "fallback_used", r->lower_body.fallback_used, "free_knee_changed",
                  r->lower_body.free_knee_changed, "free_reach_error",
                  r->lower_body.free_reach_error, "ankle_clamped", r->lower_body.ankle_clamped));
    json_object_set_new(o, "limits_exceeded", json_integer(r->limits_exceeded));
    if (set) {
        json_t *sv = json_object();
        for (int q = 0; q < POISE_SHAPE_DIM; q++)
            if (vec->v[q] != 0)
                json_object_set_new(sv, poise_shape_param_name(q), json_real(vec->v[q]));
        double at[POISE_SHAPE_MAX_SWITCHES];
        int n = poise_shape_set_switch_points(set, at);
        json_t *sw = json_array();
        for (int k = 0; k < n; k++)
            json_array_append_new(sw, json_real(at[k]));
        json_object_set_new(o, "set",
                            json_pack("{s:s,s:f,s:o,s:o,s:o}", "name", set->name, "intensity",
                                      intensity, "object",
                                      vec->has_object ? v3(vec->object) : json_null(),
                                      "shape_vector", sv, "switches", sw));
    }
    json_t *params = poise_shape_params_to_json(p);
    json_object_set_new(o, "params", params ? params : json_null());
    char *text = json_dumps(o, JSON_INDENT(2) | JSON_PRESERVE_ORDER);
    json_decref(o);
    if (!text) return poise_error_set(err, "%s: out of memory writing the report", path);
    size_t len = strlen(text);
    text[len] = '\n'; /* replace the NUL: written with an explicit length */
    int rc = poise_atomic_write(path, text, len + 1, err);
    free(text);
    return rc;
}

int cmd_pose(int argc, char **argv) {
    pose_args a;
    int pr = parse_args(argc, argv, &a);
    if (pr) return pr > 0 ? 0 : 2;
    poise_error err;
    poise_body body;
    if (poise_body_init(&body, a.height, &err)) return cli_fail("--height: %s", err.message);
    poise_shape_params base;
    poise_shape_params_default(&body, &base);
    if (a.params && poise_shape_params_load(a.params, &base, &err)) return cli_fail_err(&err);
    for (int s = 0; s < 2; s++)
        if (a.reach[s]) {
            base.reach[s].active = 1;
            base.reach[s].target = poise_v3(a.reach_at[s][0], a.reach_at[s][1], a.reach_at[s][2]);
        }
    if (a.has_gaze) {
        base.gaze_active = 1;
        base.gaze_point = poise_v3(a.gaze[0], a.gaze[1], a.gaze[2]);
        base.head_weight = a.gaze_weight;
    }
    if (a.has_balance) {
        base.balance.mode = POISE_BALANCE_FEET;
        base.balance.u = a.balance[0], base.balance.v = a.balance[1];
    }
    poise_shape_set set;
    int have_set = 0;
    if (a.set) {
        if (poise_shape_set_builtin(a.set, &set, &err)) return cli_fail_err(&err);
        have_set = 1;
    } else if (a.shape) {
        if (poise_shape_set_load(a.shape, &set, &err)) return cli_fail_err(&err);
        have_set = 1;
    }
    poise_shape_params p = base;
    poise_shape_vector vec;
    memset(&vec, 0, sizeof vec);
    if (have_set) {
        poise_vec3 obj = poise_v3(a.object[0], a.object[1], a.object[2]);
        if (poise_shape_set_eval(&set, a.intensity, a.has_object ? &obj : NULL, base.feet, &vec,
                                 &err))
            return cli_fail_err(&err);
        if (vec.has_object && poise_shape_point_inside_body(&body, base.feet, vec.object, NULL))
            return cli_fail("--object (%.3f, %.3f, %.3f) m is inside the body: place it outside",
                            vec.object.x, vec.object.y, vec.object.z);
        if (a.perturb != 0)
            poise_shape_vector_perturb(&vec, (unsigned long long)a.seed, a.perturb, &set, &vec);
        poise_shape_vector_apply(&vec, &base, &p);
    } else if (a.has_object) {
        cli_warn("--object has no effect without --set or --shape");
    }
    poise_shape_result r;
    int rc = poise_shape_solve(&body, &p, NULL, &r, &err);
    if (rc) return cli_fail_err(&err);
    if (poise_canonical_bvh_write(a.out, &body, &r.pose, 1, 1.0 / 30, &err))
        return cli_fail_err(&err);
    if (a.report && write_report(a.report, &p, &r, have_set ? &set : NULL, a.intensity, &vec, &err))
        return cli_fail_err(&err);
    char label[96];
    if (have_set)
        snprintf(label, sizeof label, "%s at %.2f", set.name, a.intensity);
    else
        snprintf(label, sizeof label, "%s", a.params ? "parameters" : "neutral");
    printf("%s: %s: COM %.2f mm from target%s, feet drift %.1e m", a.out, label,
           r.com_error_m * 1000,
           r.target_inside_support ? "" : " (target outside the support polygon)", r.feet_drift_m);
    for (int s = 0; s < 2; s++)
        if (r.reach[s].active)
            printf(", %s wrist %s (%.1f mm)", s ? "right" : "left",
                   r.reach[s].reachable ? "on target" : "OUT OF REACH", r.reach[s].error_m * 1000);
    printf(", %d iterations, %.0f us\n", r.iterations, r.solve_us);
    return 0;
}
