/* Track files (capture/poise/tracks.h). */
#define _POSIX_C_SOURCE 200809L /* fmemopen */
#include "poise/tracks.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "poise/atomic_file.h"

static const char HEADER[] = "frame,camera,tag_id,x0,y0,x1,y1,x2,y2,x3,y3,margin";
#define NFIELDS 12
#define MAX_LINE 4096

int poise_tracks_push(poise_tracks *t, const poise_track_row *row, poise_error *err) {
    if (t->count == t->capacity) {
        size_t cap = t->capacity ? 2 * t->capacity : 256;
        poise_track_row *p = realloc(t->rows, cap * sizeof *p);
        if (!p) return poise_error_set(err, "out of memory (%zu track rows)", t->count);
        t->rows = p, t->capacity = cap;
    }
    t->rows[t->count++] = *row;
    return 0;
}

static int row_cmp(const void *a, const void *b) {
    const poise_track_row *x = a, *y = b;
    if (x->frame != y->frame) return x->frame < y->frame ? -1 : 1;
    if (x->camera != y->camera) return x->camera < y->camera ? -1 : 1;
    if (x->tag_id != y->tag_id) return x->tag_id < y->tag_id ? -1 : 1;
    return 0;
}

void poise_tracks_sort(poise_tracks *t) {
    if (t->count > 1) qsort(t->rows, t->count, sizeof *t->rows, row_cmp);
}

int poise_tracks_set_camera_name(poise_tracks *t, int i, const char *name, poise_error *err) {
    if (i < 0 || i >= POISE_TRACKS_MAX_CAMERAS)
        return poise_error_set(err, "camera index %d out of range (max %d cameras)", i,
                               POISE_TRACKS_MAX_CAMERAS);
    char *copy = NULL;
    if (name) {
        copy = malloc(strlen(name) + 1);
        if (!copy) return poise_error_set(err, "out of memory");
        strcpy(copy, name);
    }
    free(t->camera_names[i]);
    t->camera_names[i] = copy;
    return 0;
}

void poise_tracks_free(poise_tracks *t) {
    free(t->rows);
    for (int i = 0; i < POISE_TRACKS_MAX_CAMERAS; i++)
        free(t->camera_names[i]);
    memset(t, 0, sizeof *t);
}

/* ---- reading ---- */

static void chomp(char *s) {
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == '\n' || s[n - 1] == '\r' || s[n - 1] == ' ' || s[n - 1] == '\t'))
        s[--n] = '\0';
}

static char *skip_space(char *s) {
    while (*s == ' ' || *s == '\t')
        s++;
    return s;
}

/* "# key: value" metadata before the header. Unknown keys are ignored. */
static int parse_meta(poise_tracks *t, char *line, const char *path, long ln, poise_error *err) {
    char *s = skip_space(line + 1);
    if (!strncmp(s, "family:", 7)) {
        s = skip_space(s + 7);
        /* Not cut short: a name cut to fit could end in spaces, which the
         * writer would keep and the reader trim (found by fuzz_tracks). */
        if (strlen(s) >= sizeof t->family)
            return poise_error_set(err, "%s:%ld: '# family:' value longer than %zu characters",
                                   path, ln, sizeof t->family - 1);
        snprintf(t->family, sizeof t->family, "%s", s);
    } else if (!strncmp(s, "frames:", 7)) {
        char *end;
        long v = strtol(s + 7, &end, 10);
        if (end == s + 7 || v < 0 || v > INT_MAX)
            return poise_error_set(err, "%s:%ld: bad '# frames:' value", path, ln);
        t->nframes = (int)v;
    } else if (!strncmp(s, "fps:", 4)) {
        char *end;
        double v = strtod(s + 4, &end);
        if (end == s + 4 || *skip_space(end) || !(v >= POISE_FPS_MIN && v <= POISE_FPS_MAX))
            return poise_error_set(err,
                                   "%s:%ld: bad '# fps:' value (expected one number in [%g, "
                                   "%g] frames/s)",
                                   path, ln, POISE_FPS_MIN, POISE_FPS_MAX);
        t->fps = v;
    } else if (!strncmp(s, "cameras:", 8)) {
        char *end;
        long v = strtol(s + 8, &end, 10);
        if (end == s + 8 || v < 0 || v > POISE_TRACKS_MAX_CAMERAS)
            return poise_error_set(err, "%s:%ld: bad '# cameras:' value (0..%d)", path, ln,
                                   POISE_TRACKS_MAX_CAMERAS);
        t->ncameras = (int)v;
        /* Optional names in parentheses, space separated. */
        char *open = strchr(end, '('), *close = open ? strchr(open, ')') : NULL;
        if (open && close) {
            *close = '\0';
            int i = 0;
            char *save = NULL; /* strtok_r: strtok's hidden state is global */
            for (char *tok = strtok_r(open + 1, " \t", &save); tok && i < v;
                 tok = strtok_r(NULL, " \t", &save))
                if (poise_tracks_set_camera_name(t, i++, strcmp(tok, "-") ? tok : NULL, err))
                    return -1;
        }
    }
    return 0;
}

static int parse_int_field(const char *s, long lo, long hi, int *out) {
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || *skip_space(end) != '\0' || errno || v < lo || v > hi) return -1;
    *out = (int)v;
    return 0;
}

static int parse_double_field(const char *s, double *out) {
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *skip_space(end) != '\0' || errno || !isfinite(v)) return -1;
    *out = v;
    return 0;
}

static int parse_row(char *line, int nfields, poise_track_row *r, const char *path, long ln,
                     poise_error *err) {
    static const char *const names[NFIELDS] = {"frame", "camera", "tag_id", "x0", "y0", "x1",
                                               "y1",    "x2",     "y2",     "x3", "y3", "margin"};
    char *field[NFIELDS];
    int n = 0;
    for (char *s = line;; n++) {
        if (n < NFIELDS) field[n] = skip_space(s);
        char *comma = strchr(s, ',');
        if (!comma) {
            n++;
            break;
        }
        *comma = '\0';
        s = comma + 1;
    }
    if (n != nfields)
        return poise_error_set(err, "%s:%ld: expected %d fields as in the header (%s%s), found %d",
                               path, ln, nfields, HEADER, nfields > NFIELDS ? ",..." : "", n);
    int bad = -1;
    if (parse_int_field(field[0], 0, INT_MAX, &r->frame))
        bad = 0;
    else if (parse_int_field(field[1], 0, POISE_TRACKS_MAX_CAMERAS - 1, &r->camera))
        bad = 1;
    else if (parse_int_field(field[2], 0, INT_MAX, &r->tag_id))
        bad = 2;
    else {
        for (int k = 0; k < 8 && bad < 0; k++)
            if (parse_double_field(field[3 + k], &r->corners[k / 2][k % 2])) bad = 3 + k;
        if (bad < 0 && parse_double_field(field[11], &r->margin)) bad = 11;
    }
    if (bad >= 0)
        return poise_error_set(err, "%s:%ld: field %d (%s): '%s' is not a valid %s", path, ln,
                               bad + 1, names[bad], field[bad],
                               bad < 3 ? "non-negative integer" : "finite number");
    return 0;
}

/* Reads a whole track file from fp (closed by the caller); path names it in errors. */
static int load_stream(FILE *fp, const char *path, poise_tracks *t, poise_error *err) {
    char line[MAX_LINE];
    long ln = 0;
    int have_header = 0, nfields = NFIELDS, rc = 0, max_frame = -1, max_camera = -1;
    while (fgets(line, sizeof line, fp)) {
        ln++;
        size_t len = strlen(line);
        if (len == sizeof line - 1 && line[len - 1] != '\n' && !feof(fp)) {
            rc = poise_error_set(err, "%s:%ld: line longer than %d characters", path, ln,
                                 MAX_LINE - 2);
            break;
        }
        chomp(line);
        char *s = skip_space(line);
        if (*s == '\0') continue;
        if (*s == '#') {
            if (!have_header && (rc = parse_meta(t, s, path, ln, err))) break;
            continue;
        }
        if (!have_header) {
            /* Extra columns after margin (a truth file's "visible") are allowed and
             * ignored. */
            size_t hl = strlen(HEADER);
            if (strncmp(s, HEADER, hl) || (s[hl] != '\0' && s[hl] != ',')) {
                rc =
                    poise_error_set(err, "%s:%ld: expected the header line '%s'", path, ln, HEADER);
                break;
            }
            for (const char *q = s + hl; *q; q++)
                nfields += *q == ',';
            have_header = 1;
            continue;
        }
        poise_track_row r;
        if ((rc = parse_row(s, nfields, &r, path, ln, err))) break;
        if ((rc = poise_tracks_push(t, &r, err))) break;
        if (r.frame > max_frame) max_frame = r.frame;
        if (r.camera > max_camera) max_camera = r.camera;
    }
    if (!rc && ferror(fp)) rc = poise_error_set(err, "%s: read error", path);
    if (!rc && !have_header)
        rc = poise_error_set(err, "%s: no header line '%s' (empty or not a track file)", path,
                             HEADER);
    if (!rc && t->ncameras && max_camera >= t->ncameras)
        rc = poise_error_set(err, "%s: camera index %d but '# cameras: %d'", path, max_camera,
                             t->ncameras);
    if (!rc && t->nframes && max_frame >= t->nframes)
        rc = poise_error_set(err, "%s: frame %d but '# frames: %d'", path, max_frame, t->nframes);
    if (rc) {
        poise_tracks_free(t);
        return rc;
    }
    if (!t->ncameras) t->ncameras = max_camera + 1;
    if (!t->nframes) t->nframes = max_frame + 1;
    return 0;
}

int poise_tracks_load(const char *path, poise_tracks *t, poise_error *err) {
    memset(t, 0, sizeof *t);
    FILE *fp = fopen(path, "r");
    if (!fp) return poise_error_set(err, "%s: cannot open: %s", path, strerror(errno));
    int rc = load_stream(fp, path, t, err);
    fclose(fp);
    return rc;
}

int poise_tracks_parse(const char *text, size_t size, const char *source, poise_tracks *t,
                       poise_error *err) {
    memset(t, 0, sizeof *t);
    if (size == 0) /* fmemopen rejects an empty buffer */
        return poise_error_set(err, "%s: no header line '%s' (empty or not a track file)", source,
                               HEADER);
    FILE *fp = fmemopen((void *)text, size, "r");
    if (!fp) return poise_error_set(err, "%s: cannot read: %s", source, strerror(errno));
    int rc = load_stream(fp, source, t, err);
    fclose(fp);
    return rc;
}

/* ---- writing ---- */

int poise_tracks_save(const char *path, const poise_tracks *t, poise_error *err) {
    poise_track_row *sorted = NULL;
    if (t->count) {
        sorted = malloc(t->count * sizeof *sorted);
        if (!sorted) return poise_error_set(err, "%s: out of memory", path);
        memcpy(sorted, t->rows, t->count * sizeof *sorted);
        qsort(sorted, t->count, sizeof *sorted, row_cmp);
    }
    poise_atomic_file af;
    if (poise_atomic_open(&af, path, err)) {
        free(sorted);
        return -1;
    }
    FILE *fp = af.fp;
    fprintf(fp, "# poise tracks v1\n"
                "# pixels: OpenCV pixel-centre convention, (0,0) = centre of the top-left pixel\n"
                "# corners: AprilTag order (upright tag: bottom-left, bottom-right, top-right, "
                "top-left)\n");
    if (t->family[0]) fprintf(fp, "# family: %s\n", t->family);
    if (t->ncameras > 0) {
        fprintf(fp, "# cameras: %d", t->ncameras);
        int named = 0;
        for (int i = 0; i < t->ncameras && i < POISE_TRACKS_MAX_CAMERAS; i++)
            named |= t->camera_names[i] != NULL;
        if (named) {
            fputs(" (", fp);
            for (int i = 0; i < t->ncameras && i < POISE_TRACKS_MAX_CAMERAS; i++) {
                const char *n = t->camera_names[i];
                /* names are space separated: keep them single tokens */
                fprintf(fp, "%s%s", i ? " " : "", n && *n && !strpbrk(n, " \t()") ? n : "-");
            }
            fputc(')', fp);
        }
        fputc('\n', fp);
    }
    if (t->nframes > 0) fprintf(fp, "# frames: %d\n", t->nframes);
    if (t->fps > 0) fprintf(fp, "# fps: %.10g\n", t->fps);
    fprintf(fp, "%s\n", HEADER);
    for (size_t i = 0; i < t->count; i++) {
        const poise_track_row *r = &sorted[i];
        fprintf(fp, "%d,%d,%d", r->frame, r->camera, r->tag_id);
        for (int k = 0; k < 4; k++)
            fprintf(fp, ",%.3f,%.3f", r->corners[k][0], r->corners[k][1]);
        fprintf(fp, ",%.2f\n", r->margin);
    }
    free(sorted);
    if (ferror(fp)) {
        poise_atomic_abort(&af);
        return poise_error_set(err, "%s: write error", path);
    }
    return poise_atomic_commit(&af, err);
}
