/* Rig files (capture/poise/rig.h): read with positions in every error, write atomically. */
#include "poise/rig.h"

#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "poise/atomic_file.h"
#include "poise/json_loc.h"

int poise_rig_alloc(poise_rig *rig, int n, poise_error *err) {
    rig->ncameras = 0;
    rig->cameras = NULL;
    if (n < 0) return poise_error_set(err, "rig: negative camera count %d", n);
    if (n == 0) return 0;
    rig->cameras = calloc((size_t)n, sizeof *rig->cameras);
    if (!rig->cameras) return poise_error_set(err, "rig: out of memory for %d cameras", n);
    rig->ncameras = n;
    return 0;
}

void poise_rig_free(poise_rig *rig) {
    free(rig->cameras);
    rig->cameras = NULL;
    rig->ncameras = 0;
}

static const char *const camera_keys[] = {"name", "width", "height", "fx", "fy", "cx",
                                          "cy",   "dist",  "R",      "t",  NULL};

static int read_camera(const poise_jdoc *doc, const json_t *obj, int index, poise_camera *cam,
                       poise_error *err) {
    char what[64];
    snprintf(what, sizeof what, "camera %d", index);
    if (poise_jr_keys(doc, obj, what, camera_keys, err)) return -1;
    const char *name = NULL;
    long w = 0, h = 0;
    if (poise_jr_string(doc, obj, "name", 1, &name, err)) return -1;
    if (!name[0] || strlen(name) >= POISE_CAMERA_NAME_MAX)
        return poise_jdoc_fail(doc, poise_jdoc_value_at(doc, obj, "name"), err,
                               "camera name must be 1..%d characters", POISE_CAMERA_NAME_MAX - 1);
    snprintf(cam->name, sizeof cam->name, "%s", name);
    if (poise_jr_int(doc, obj, "width", 1, 1, 65536, &w, err) ||
        poise_jr_int(doc, obj, "height", 1, 1, 65536, &h, err))
        return -1;
    cam->width = (int)w, cam->height = (int)h;
    if (poise_jr_number(doc, obj, "fx", 1, 1e-9, 1e9, &cam->fx, err) ||
        poise_jr_number(doc, obj, "fy", 1, 1e-9, 1e9, &cam->fy, err) ||
        poise_jr_number(doc, obj, "cx", 1, -10.0 * w, 11.0 * w, &cam->cx, err) ||
        poise_jr_number(doc, obj, "cy", 1, -10.0 * h, 11.0 * h, &cam->cy, err) ||
        poise_jr_numbers(doc, obj, "dist", 1, 5, cam->dist, err) ||
        poise_jr_numbers(doc, obj, "R", 1, 9, cam->R.m, err))
        return -1;
    double t[3];
    if (poise_jr_numbers(doc, obj, "t", 1, 3, t, err)) return -1;
    cam->t = poise_v3(t[0], t[1], t[2]);
    poise_error why;
    if (poise_camera_validate(cam, &why)) {
        /* Point at the field most likely at fault: R for rotations, else the object. */
        poise_jpos at = strncmp(why.message, "R ", 2) == 0 ? poise_jdoc_value_at(doc, obj, "R")
                                                           : poise_jdoc_at(doc, obj);
        return poise_jdoc_fail(doc, at, err, "camera '%s': %s", cam->name, why.message);
    }
    return 0;
}

static int read_rig(const poise_jdoc *doc, poise_rig *rig, poise_error *err) {
    static const char *const top_keys[] = {"cameras", NULL};
    if (poise_jr_keys(doc, doc->root, "rig", top_keys, err)) return -1;
    const json_t *cams = json_object_get(doc->root, "cameras");
    if (!cams)
        return poise_jdoc_fail(doc, poise_jdoc_at(doc, doc->root), err,
                               "missing key 'cameras' (a list of camera objects)");
    if (!json_is_array(cams))
        return poise_jdoc_fail(doc, poise_jdoc_value_at(doc, doc->root, "cameras"), err,
                               "'cameras' must be a list of camera objects");
    int n = (int)json_array_size(cams);
    if (n == 0)
        return poise_jdoc_fail(doc, poise_jdoc_value_at(doc, doc->root, "cameras"), err,
                               "'cameras' is empty: a rig needs at least one camera");
    if (poise_rig_alloc(rig, n, err)) return -1;
    for (int i = 0; i < n; i++) {
        const json_t *c = json_array_get(cams, (size_t)i);
        if (!json_is_object(c)) {
            poise_rig_free(rig);
            return poise_jdoc_fail(doc, poise_jdoc_index_at(doc, cams, (size_t)i), err,
                                   "camera %d must be an object {\"name\", \"width\", ...}", i);
        }
        if (read_camera(doc, c, i, &rig->cameras[i], err)) {
            poise_rig_free(rig);
            return -1;
        }
        for (int j = 0; j < i; j++)
            if (!strcmp(rig->cameras[j].name, rig->cameras[i].name)) {
                char name[POISE_CAMERA_NAME_MAX];
                snprintf(name, sizeof name, "%s", rig->cameras[i].name);
                poise_rig_free(rig);
                return poise_jdoc_fail(doc, poise_jdoc_value_at(doc, c, "name"), err,
                                       "duplicate camera name '%s' (cameras %d and %d)", name, j,
                                       i);
            }
    }
    return 0;
}

int poise_rig_parse(const char *text, const char *source, poise_rig *rig, poise_error *err) {
    rig->ncameras = 0, rig->cameras = NULL;
    poise_jdoc doc;
    if (poise_jdoc_parse(text, strlen(text), source, &doc, err)) return -1;
    int rc = read_rig(&doc, rig, err);
    poise_jdoc_free(&doc);
    return rc;
}

int poise_rig_load(const char *path, poise_rig *rig, poise_error *err) {
    rig->ncameras = 0, rig->cameras = NULL;
    poise_jdoc doc;
    if (poise_jdoc_load(path, &doc, err)) return -1;
    int rc = read_rig(&doc, rig, err);
    poise_jdoc_free(&doc);
    return rc;
}

static void put_numbers(FILE *fp, const double *v, int n) {
    fputc('[', fp);
    for (int i = 0; i < n; i++)
        fprintf(fp, "%s%.17g", i ? ", " : "", v[i]);
    fputc(']', fp);
}

int poise_rig_save(const char *path, const poise_rig *rig, poise_error *err) {
    if (rig->ncameras < 1) return poise_error_set(err, "%s: a rig needs at least one camera", path);
    for (int i = 0; i < rig->ncameras; i++) {
        const poise_camera *c = &rig->cameras[i];
        if (poise_camera_validate(c, err))
            return poise_error_prefix(err, "%s: camera %d '%s'", path, i, c->name);
        if (!c->name[0] || strpbrk(c->name, "\"\\\n\r\t"))
            return poise_error_set(err, "%s: camera %d: name must be non-empty plain text", path,
                                   i);
    }
    poise_atomic_file af;
    if (poise_atomic_open(&af, path, err)) return -1;
    FILE *fp = af.fp;
    fprintf(fp, "{\n  \"cameras\": [\n");
    for (int i = 0; i < rig->ncameras; i++) {
        const poise_camera *c = &rig->cameras[i];
        fprintf(fp,
                "    {\"name\": \"%s\", \"width\": %d, \"height\": %d,\n"
                "     \"fx\": %.17g, \"fy\": %.17g, \"cx\": %.17g, \"cy\": %.17g,\n"
                "     \"dist\": ",
                c->name, c->width, c->height, c->fx, c->fy, c->cx, c->cy);
        put_numbers(fp, c->dist, 5);
        fprintf(fp, ",\n     \"R\": ");
        put_numbers(fp, c->R.m, 9);
        fprintf(fp, ",\n     \"t\": ");
        double t[3] = {c->t.x, c->t.y, c->t.z};
        put_numbers(fp, t, 3);
        fprintf(fp, "}%s\n", i + 1 < rig->ncameras ? "," : "");
    }
    fprintf(fp, "  ]\n}\n");
    return poise_atomic_commit(&af, err);
}
