/* poise sets: the shape sets, what each drives and where its states switch. */
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "poise/shape_set.h"

static const char sets_help[] =
    "usage: poise sets [--json] [--show NAME] [--shape FILE.json]\n"
    "\n"
    "Lists the built-in shape sets of the body shape solver (paper section 7): name,\n"
    "intensity range, description, the shape parameters each drives (a suffix like\n"
    "(-x) means the value follows the object's direction: x = to the character's\n"
    "left, z = in front), the states it fixes and where states switch with the\n"
    "intensity. Use a set with: poise pose --set NAME --intensity X.\n"
    "\n"
    "options:\n"
    "  --json            the same as a JSON array (name, description, intensity,\n"
    "                    drives, directions, states, switches, anticipation, figure)\n"
    "  --show NAME       print a set's full definition in the shape-set schema, a\n"
    "                    starting point for your own (docs/shape-sets.md)\n"
    "  --shape FILE.json also list (or validate) a shape set file of your own\n"
    "  -h, --help        this text\n";

static json_t *set_json(const poise_shape_set *s) {
    json_t *o = json_object();
    json_object_set_new(o, "name", json_string(s->name));
    json_object_set_new(o, "description", json_string(s->description));
    json_object_set_new(o, "intensity", json_pack("[ff]", s->min_intensity, s->max_intensity));
    json_t *drives = json_array(), *dirs = json_object();
    for (int p = 0; p < POISE_SHAPE_DIM; p++) {
        if (!poise_shape_set_drives(s, p)) continue;
        json_array_append_new(drives, json_string(poise_shape_param_name(p)));
        if (s->dir[p])
            json_object_set_new(dirs, poise_shape_param_name(p),
                                json_string(poise_shape_dir_name(s->dir[p])));
    }
    json_object_set_new(o, "drives", drives);
    json_object_set_new(o, "directions", dirs);
    json_t *st = json_object();
    for (int k = 0; k < POISE_SHAPE_STATE_COUNT; k++)
        if (s->states[k] >= 0)
            json_object_set_new(st, poise_shape_state_name(k),
                                json_string(poise_shape_state_value_name(k, s->states[k])));
    json_object_set_new(o, "states", st);
    json_t *sw = json_array();
    for (int k = 0; k < s->nswitches; k++) {
        const poise_shape_switch *w = &s->switches[k];
        json_array_append_new(
            sw, json_pack("{s:s,s:f,s:s,s:s}", "state", poise_shape_state_name(w->state), "at",
                          w->at, "below", poise_shape_state_value_name(w->state, w->below), "above",
                          poise_shape_state_value_name(w->state, w->above)));
    }
    json_object_set_new(o, "switches", sw);
    json_object_set_new(o, "anticipation", json_real(s->anticipation));
    json_t *fig = json_array();
    for (int k = 0; k < s->nfigure; k++)
        json_array_append_new(fig, json_real(s->figure[k]));
    json_object_set_new(o, "figure", fig);
    return o;
}

static void set_text(const poise_shape_set *s) {
    printf("%s  [%g, %g]\n  %s\n  drives:", s->name, s->min_intensity, s->max_intensity,
           s->description);
    for (int p = 0; p < POISE_SHAPE_DIM; p++) {
        if (!poise_shape_set_drives(s, p)) continue;
        printf(" %s", poise_shape_param_name(p));
        if (s->dir[p]) printf("(%s)", poise_shape_dir_name(s->dir[p]));
    }
    printf("\n  states:");
    int any = 0;
    for (int k = 0; k < POISE_SHAPE_STATE_COUNT; k++)
        if (s->states[k] >= 0)
            printf(" %s=%s", poise_shape_state_name(k),
                   poise_shape_state_value_name(k, s->states[k])),
                any = 1;
    if (!any) printf(" (base)");
    printf("\n");
    for (int k = 0; k < s->nswitches; k++) {
        const poise_shape_switch *w = &s->switches[k];
        printf("  switch: %s = %s below %g, %s from %g up\n", poise_shape_state_name(w->state),
               poise_shape_state_value_name(w->state, w->below), w->at,
               poise_shape_state_value_name(w->state, w->above), w->at);
    }
    if (s->anticipation > 0)
        printf("  negative intensities: anticipation, -%g x the positive vector\n",
               s->anticipation);
    if (s->nfigure) {
        printf("  figure intensities:");
        for (int k = 0; k < s->nfigure; k++)
            printf(" %g", s->figure[k]);
        printf("\n");
    }
}

int cmd_sets(int argc, char **argv) {
    int as_json = 0;
    const char *show = NULL, *file = NULL;
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) {
            fputs(sets_help, stdout);
            return 0;
        } else if (!strcmp(argv[i], "--json")) {
            as_json = 1;
        } else if ((!strcmp(argv[i], "--show") || !strcmp(argv[i], "--shape")) && i + 1 < argc) {
            if (!strcmp(argv[i], "--show"))
                show = argv[++i];
            else
                file = argv[++i];
        } else {
            return cli_fail("sets: unknown option or missing value '%s' (poise sets --help)",
                            argv[i]);
        }
    }
    poise_error err;
    poise_shape_set s;
    if (show) {
        if (poise_shape_set_builtin(show, &s, &err)) return cli_fail_err(&err);
        for (int i = 0; i < poise_shape_set_builtin_count(); i++)
            if (!strcmp(poise_shape_set_builtin_name(i), show))
                fputs(poise_shape_set_builtin_json(i), stdout);
        return 0;
    }
    json_t *arr = json_array();
    int n = poise_shape_set_builtin_count();
    for (int i = 0; i <= n; i++) {
        if (i == n) {
            if (!file) break;
            if (poise_shape_set_load(file, &s, &err)) {
                json_decref(arr);
                return cli_fail_err(&err);
            }
        } else if (poise_shape_set_builtin(poise_shape_set_builtin_name(i), &s, &err)) {
            json_decref(arr);
            return cli_fail_err(&err);
        }
        if (as_json)
            json_array_append_new(arr, set_json(&s));
        else
            set_text(&s), printf("\n");
    }
    if (as_json) {
        char *t = json_dumps(arr, JSON_INDENT(2) | JSON_PRESERVE_ORDER);
        if (t) puts(t);
        free(t);
    } else {
        printf("use: poise pose --set NAME --intensity X [--object x,y,z] -o POSE.bvh\n");
    }
    json_decref(arr);
    return 0;
}
