/* Rig-map files (JSON, jansson): a starting map ("base") plus overrides ("map").
 * Schema and example: docs/rig-maps.md, data-synthetic/maps/. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "poise/rigmap.h"
#include "poise/text_file.h"
#include "rigmap_internal.h"

/* Source joint for a name from a map file: the exact name first, then the same
 * comparison presets use (case-insensitive, namespace dropped) when that is
 * unambiguous. -1 when there is none; -2 when the loose match is ambiguous. */
static int find_source(const poise_clip *clip, const char *name) {
    int found = -1;
    for (int j = 0; j < clip->njoints; j++)
        if (!strcmp(clip->joints[j].name, name)) return j;
    for (int j = 0; j < clip->njoints; j++) {
        if (!rigmap_name_eq(clip->joints[j].name, rigmap_base_name(name))) continue;
        if (found >= 0) return -2;
        found = j;
    }
    return found;
}

static int apply_base(const char *base, const char *name, const poise_clip *clip, poise_rigmap *map,
                      poise_error *err) {
    if (!strcmp(base, "auto")) {
        poise_rigmap_guess(clip, map);
        return 0;
    }
    if (!strcmp(base, "heuristic")) {
        poise_rigmap_heuristic(clip, map);
        return 0;
    }
    if (!strcmp(base, "none")) {
        poise_rigmap_clear(map);
        map->method = "file";
        return 0;
    }
    if (poise_rigmap_from_preset(clip, base, map, err))
        return poise_error_prefix(err, "%s: \"base\"", name);
    return 0;
}

static int apply_overrides(json_t *entries, const char *name, const poise_clip *clip,
                           poise_rigmap *map, poise_error *err) {
    const char *key;
    json_t *value;
    json_object_foreach(entries, key, value) {
        int t = poise_rigmap_target_from_name(key);
        if (t < 0)
            return poise_error_set(err,
                                   "%s: \"map\": '%s' is not a canonical joint or end site "
                                   "(pelvis, abdomen, chest, neck, head, collar_l, shoulder_l, "
                                   "elbow_l, wrist_l, hip_l, knee_l, ankle_l, ..._r, head_top, "
                                   "hand_l, hand_r, toe_l, toe_r)",
                                   name, key);
        if (json_is_null(value)) {
            map->source[t] = POISE_RIGMAP_NONE;
        } else if (json_is_string(value)) {
            const char *src = json_string_value(value);
            int s = find_source(clip, src);
            if (s == -2)
                return poise_error_set(err,
                                       "%s: \"map\": %s -> '%s' matches several joints of "
                                       "the clip; give the exact name",
                                       name, key, src);
            if (s < 0)
                return poise_error_set(err,
                                       "%s: \"map\": %s -> '%s': the clip has no joint of "
                                       "that name",
                                       name, key, src);
            map->source[t] = s;
        } else {
            return poise_error_set(err,
                                   "%s: \"map\": %s: expected a source joint name (string) "
                                   "or null",
                                   name, key);
        }
        map->overrides++;
    }
    return 0;
}

int poise_rigmap_parse(const char *text, size_t len, const char *name, const poise_clip *clip,
                       poise_rigmap *map, poise_error *err) {
    json_error_t jerr;
    json_t *root = json_loadb(text, len, JSON_REJECT_DUPLICATES, &jerr);
    if (!root) return poise_error_set(err, "%s:%d:%d: %s", name, jerr.line, jerr.column, jerr.text);
    int rc = -1;
    poise_rigmap work;
    const char *base = "auto";
    json_t *entries = NULL;
    if (!json_is_object(root)) {
        poise_error_set(err, "%s: expected a JSON object {\"base\": ..., \"map\": {...}}", name);
        goto done;
    }
    const char *key;
    json_t *value;
    json_object_foreach(root, key, value) {
        if (!strcmp(key, "base")) {
            if (!json_is_string(value)) {
                poise_error_set(err,
                                "%s: \"base\": expected a string (auto, heuristic, none or a "
                                "preset name)",
                                name);
                goto done;
            }
            base = json_string_value(value);
        } else if (!strcmp(key, "map")) {
            if (!json_is_object(value)) {
                poise_error_set(err,
                                "%s: \"map\": expected an object {\"<canonical>\": "
                                "\"<source joint>\" | null}",
                                name);
                goto done;
            }
            entries = value;
        } else if (strcmp(key, "description")) {
            poise_error_set(err, "%s: unknown key '%s' (expected base, map, description)", name,
                            key);
            goto done;
        }
    }
    if (apply_base(base, name, clip, &work, err)) goto done;
    work.overrides = 0;
    if (entries && apply_overrides(entries, name, clip, &work, err)) goto done;
    if (poise_rigmap_check(clip, &work, err)) {
        poise_error_prefix(err, "%s", name);
        goto done;
    }
    *map = work;
    rc = 0;
done:
    json_decref(root);
    return rc;
}

int poise_rigmap_load(const char *path, const poise_clip *clip, poise_rigmap *map,
                      poise_error *err) {
    char *buf;
    size_t len;
    if (poise_text_file_read(path, 0, &buf, &len, err)) return -1;
    int rc = poise_rigmap_parse(buf, len, path, clip, map, err);
    free(buf);
    return rc;
}
