/* Calibration boards (capture/poise/board.h). */
#include "poise/board.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "poise/atomic_file.h"
#include "poise/tags.h"
#include "poise/text_file.h"

#define MAX_PAGE_PX 20000

static int finite_pos(double v) {
    return isfinite(v) && v > 0;
}

int poise_board_validate(const poise_board *b, poise_error *err) {
    if (b->rows < 1 || b->cols < 1 || b->rows > 1000 || b->cols > 1000)
        return poise_error_set(err, "board: rows %d x cols %d: expected 1..1000 each", b->rows,
                               b->cols);
    if (!(isfinite(b->margin) && b->margin >= 0))
        return poise_error_set(err, "board: margin %g: expected a length >= 0 (m)", b->margin);
    if (b->type == POISE_BOARD_CHESSBOARD) {
        if (b->rows < 2 || b->cols < 2)
            return poise_error_set(err, "chessboard: %dx%d inner corners: expected at least 2x2",
                                   b->cols, b->rows);
        if (!finite_pos(b->square))
            return poise_error_set(err, "chessboard: square %g: expected a length > 0 (m)",
                                   b->square);
        return 0;
    }
    if (b->type != POISE_BOARD_APRILTAG_GRID) return poise_error_set(err, "board: unknown type");
    int total, black;
    if (poise_tag_family_cells(b->family, &total, &black))
        return poise_error_set(err, "board: unknown tag family '%s'", b->family);
    if (!finite_pos(b->tag_size))
        return poise_error_set(err, "board: tag_size %g: expected a length > 0 (m)", b->tag_size);
    /* Each tag needs its white border (part of its code's definition) clear of the
     * neighbour's: spacing >= 2 borders, margin >= 1 border. */
    double cell = b->tag_size / black, border = 0.5 * (total - black) * cell;
    if (!(isfinite(b->tag_spacing) && b->tag_spacing >= 2 * border - 1e-12))
        return poise_error_set(err,
                               "board: tag_spacing %g m is too small for %s: the tags' white "
                               "borders need at least %g m (%d cells of tag_size/%d)",
                               b->tag_spacing, b->family, 2 * border, total - black, black);
    if (b->margin < border - 1e-12)
        return poise_error_set(err, "board: margin %g m is below the tags' white border %g m",
                               b->margin, border);
    int n = poise_tag_family_size(b->family);
    long last = (long)b->first_id + (long)b->rows * b->cols - 1;
    if (b->first_id < 0 || last >= n)
        return poise_error_set(err, "board: ids %d..%ld do not fit family %s (ids 0..%d)",
                               b->first_id, last, b->family, n - 1);
    return 0;
}

int poise_board_make_grid(poise_board *b, const char *family, int rows, int cols, double tag_size,
                          double tag_spacing, poise_error *err) {
    memset(b, 0, sizeof *b);
    b->type = POISE_BOARD_APRILTAG_GRID;
    snprintf(b->family, sizeof b->family, "%s", family ? family : "tag36h11");
    b->rows = rows, b->cols = cols;
    b->tag_size = tag_size, b->tag_spacing = tag_spacing, b->margin = tag_spacing;
    return poise_board_validate(b, err);
}

int poise_board_make_chessboard(poise_board *b, int cols, int rows, double square,
                                poise_error *err) {
    memset(b, 0, sizeof *b);
    b->type = POISE_BOARD_CHESSBOARD;
    b->rows = rows, b->cols = cols, b->square = square, b->margin = square;
    return poise_board_validate(b, err);
}

/* ---- JSON ---- */

static int get_number(json_t *root, const char *key, int required, double *out, const char *source,
                      poise_error *err) {
    json_t *v = json_object_get(root, key);
    if (!v) {
        if (required) return poise_error_set(err, "%s: missing key \"%s\"", source, key);
        return 0;
    }
    if (!json_is_number(v)) return poise_error_set(err, "%s: \"%s\" must be a number", source, key);
    *out = json_number_value(v);
    return 0;
}

static int get_int(json_t *root, const char *key, int required, int *out, const char *source,
                   poise_error *err) {
    json_t *v = json_object_get(root, key);
    if (!v) {
        if (required) return poise_error_set(err, "%s: missing key \"%s\"", source, key);
        return 0;
    }
    if (!json_is_integer(v) || json_integer_value(v) < -1000000 || json_integer_value(v) > 1000000)
        return poise_error_set(err, "%s: \"%s\" must be an integer", source, key);
    *out = (int)json_integer_value(v);
    return 0;
}

static int check_keys(json_t *root, const char *const *allowed, const char *source,
                      poise_error *err) {
    const char *key;
    json_t *v;
    json_object_foreach(root, key, v) {
        int ok = 0;
        for (const char *const *a = allowed; *a; a++)
            ok |= !strcmp(*a, key);
        if (!ok) return poise_error_set(err, "%s: unknown key \"%s\"", source, key);
    }
    return 0;
}

int poise_board_parse(const char *text, const char *source, poise_board *b, poise_error *err) {
    memset(b, 0, sizeof *b);
    json_error_t jerr;
    json_t *root = json_loads(text, JSON_REJECT_DUPLICATES, &jerr);
    if (!root)
        return poise_error_set(err, "%s:%d:%d: %s", source, jerr.line, jerr.column, jerr.text);
    int rc = 0;
    if (!json_is_object(root)) {
        rc = poise_error_set(err, "%s: expected a JSON object", source);
        goto done;
    }
    json_t *type = json_object_get(root, "type");
    if (!json_is_string(type)) {
        rc = poise_error_set(err, "%s: missing \"type\" (\"apriltag_grid\" or \"chessboard\")",
                             source);
        goto done;
    }
    if (!strcmp(json_string_value(type), "apriltag_grid")) {
        static const char *const keys[] = {"type",        "family",   "rows",   "cols", "tag_size",
                                           "tag_spacing", "first_id", "margin", NULL};
        b->type = POISE_BOARD_APRILTAG_GRID;
        snprintf(b->family, sizeof b->family, "tag36h11");
        json_t *fam = json_object_get(root, "family");
        if (fam && !json_is_string(fam)) {
            rc = poise_error_set(err, "%s: \"family\" must be a string", source);
            goto done;
        }
        if (fam) snprintf(b->family, sizeof b->family, "%s", json_string_value(fam));
        b->margin = -1;
        if ((rc = check_keys(root, keys, source, err)) ||
            (rc = get_int(root, "rows", 1, &b->rows, source, err)) ||
            (rc = get_int(root, "cols", 1, &b->cols, source, err)) ||
            (rc = get_number(root, "tag_size", 1, &b->tag_size, source, err)) ||
            (rc = get_number(root, "tag_spacing", 1, &b->tag_spacing, source, err)) ||
            (rc = get_int(root, "first_id", 0, &b->first_id, source, err)) ||
            (rc = get_number(root, "margin", 0, &b->margin, source, err)))
            goto done;
        if (b->margin == -1) b->margin = b->tag_spacing;
    } else if (!strcmp(json_string_value(type), "chessboard")) {
        static const char *const keys[] = {"type", "rows", "cols", "square", "margin", NULL};
        b->type = POISE_BOARD_CHESSBOARD;
        b->margin = -1;
        if ((rc = check_keys(root, keys, source, err)) ||
            (rc = get_int(root, "rows", 1, &b->rows, source, err)) ||
            (rc = get_int(root, "cols", 1, &b->cols, source, err)) ||
            (rc = get_number(root, "square", 1, &b->square, source, err)) ||
            (rc = get_number(root, "margin", 0, &b->margin, source, err)))
            goto done;
        if (b->margin == -1) b->margin = b->square > 0 ? b->square : 0;
    } else {
        rc = poise_error_set(err,
                             "%s: unknown board type \"%s\" (expected \"apriltag_grid\" or "
                             "\"chessboard\")",
                             source, json_string_value(type));
        goto done;
    }
    if ((rc = poise_board_validate(b, err))) poise_error_prefix(err, "%s", source);
done:
    json_decref(root);
    return rc;
}

int poise_board_load(const char *path, poise_board *b, poise_error *err) {
    memset(b, 0, sizeof *b);
    char *text;
    size_t n;
    if (poise_text_file_read(path, (size_t)1 << 24, &text, &n, err)) return -1;
    int rc = poise_board_parse(text, path, b, err);
    free(text);
    return rc;
}

int poise_board_save(const char *path, const poise_board *b, poise_error *err) {
    if (poise_board_validate(b, err)) return poise_error_prefix(err, "%s", path);
    char buf[1024];
    if (b->type == POISE_BOARD_APRILTAG_GRID)
        snprintf(buf, sizeof buf,
                 "{\n  \"type\": \"apriltag_grid\",\n  \"family\": \"%s\",\n  \"rows\": %d,\n"
                 "  \"cols\": %d,\n  \"tag_size\": %.15g,\n  \"tag_spacing\": %.15g,\n"
                 "  \"first_id\": %d,\n  \"margin\": %.15g\n}\n",
                 b->family, b->rows, b->cols, b->tag_size, b->tag_spacing, b->first_id, b->margin);
    else
        snprintf(buf, sizeof buf,
                 "{\n  \"type\": \"chessboard\",\n  \"cols\": %d,\n  \"rows\": %d,\n"
                 "  \"square\": %.15g,\n  \"margin\": %.15g\n}\n",
                 b->cols, b->rows, b->square, b->margin);
    return poise_atomic_write(path, buf, strlen(buf), err);
}

/* ---- geometry ---- */

int poise_board_tag_count(const poise_board *b) {
    return b->type == POISE_BOARD_APRILTAG_GRID ? b->rows * b->cols : 0;
}

int poise_board_point_count(const poise_board *b) {
    return b->type == POISE_BOARD_APRILTAG_GRID ? 4 * b->rows * b->cols : b->rows * b->cols;
}

int poise_board_tag_centre(const poise_board *b, int id, poise_vec3 *out) {
    if (b->type != POISE_BOARD_APRILTAG_GRID) return -1;
    int k = id - b->first_id;
    if (k < 0 || k >= b->rows * b->cols) return -1;
    int r = k / b->cols, c = k % b->cols;
    double pitch = b->tag_size + b->tag_spacing;
    *out = poise_v3(c * pitch + 0.5 * b->tag_size, r * pitch + 0.5 * b->tag_size, 0);
    return 0;
}

int poise_board_tag_corners(const poise_board *b, int id, poise_vec3 out[4]) {
    poise_vec3 c;
    if (poise_board_tag_centre(b, id, &c)) return -1;
    const double h = 0.5 * b->tag_size;
    /* AprilTag order: bottom-left, bottom-right, top-right, top-left (y down). */
    static const double sx[4] = {-1, 1, 1, -1}, sy[4] = {1, 1, -1, -1};
    for (int i = 0; i < 4; i++)
        out[i] = poise_v3(c.x + sx[i] * h, c.y + sy[i] * h, 0);
    return 0;
}

poise_vec3 poise_board_chess_corner(const poise_board *b, int k) {
    return poise_v3((k % b->cols) * b->square, (k / b->cols) * b->square, 0);
}

void poise_board_page_size(const poise_board *b, double *w, double *h, double *ox, double *oy) {
    if (b->type == POISE_BOARD_APRILTAG_GRID) {
        *w = 2 * b->margin + b->cols * b->tag_size + (b->cols - 1) * b->tag_spacing;
        *h = 2 * b->margin + b->rows * b->tag_size + (b->rows - 1) * b->tag_spacing;
        *ox = *oy = b->margin;
    } else {
        /* (cols + 1) x (rows + 1) squares; origin at the first inner corner. */
        *w = 2 * b->margin + (b->cols + 1) * b->square;
        *h = 2 * b->margin + (b->rows + 1) * b->square;
        *ox = *oy = b->margin + b->square;
    }
}

poise_mat3 poise_board_floor_rotation(void) {
    poise_mat3 m = {{1, 0, 0, 0, 0, -1, 0, 1, 0}};
    return m;
}

int poise_board_render(const poise_board *b, double dpi, poise_image *out, poise_error *err) {
    memset(out, 0, sizeof *out);
    if (poise_board_validate(b, err)) return -1;
    if (!(isfinite(dpi) && dpi >= 10 && dpi <= 10000))
        return poise_error_set(err, "dpi %g out of range (10..10000)", dpi);
    double pw, ph, ox, oy;
    poise_board_page_size(b, &pw, &ph, &ox, &oy);
    const double ppm = dpi / 0.0254; /* pixels per metre */
    long W = lround(pw * ppm), H = lround(ph * ppm);
    if (W > MAX_PAGE_PX || H > MAX_PAGE_PX || W < 1 || H < 1)
        return poise_error_set(err, "board page %.3f x %.3f m at %g dpi is %ld x %ld px (max %d)",
                               pw, ph, dpi, W, H, MAX_PAGE_PX);

    int total = 0, black = 0;
    poise_image *bitmaps = NULL;
    double cell = 0;
    if (b->type == POISE_BOARD_APRILTAG_GRID) {
        poise_tag_family_cells(b->family, &total, &black);
        cell = b->tag_size / black;
        if (cell * ppm < 2.0)
            return poise_error_set(err,
                                   "a tag cell would be %.2f px at %g dpi: raise the dpi or the "
                                   "tag_size (a printer needs >= 2 px per cell)",
                                   cell * ppm, dpi);
        int n = b->rows * b->cols;
        bitmaps = calloc((size_t)n, sizeof *bitmaps);
        if (!bitmaps) return poise_error_set(err, "out of memory");
        for (int i = 0; i < n; i++) {
            if (poise_tag_bitmap(b->family, b->first_id + i, &bitmaps[i], NULL, err)) {
                for (int j = 0; j < i; j++)
                    poise_image_free(&bitmaps[j]);
                free(bitmaps);
                return -1;
            }
        }
    }
    out->width = out->stride = (int)W, out->height = (int)H;
    out->data = malloc((size_t)W * H);
    if (!out->data) {
        if (bitmaps)
            for (int i = 0; i < b->rows * b->cols; i++)
                poise_image_free(&bitmaps[i]);
        free(bitmaps);
        return poise_error_set(err, "out of memory (%ld x %ld page)", W, H);
    }
    const double pitch = b->tag_size + b->tag_spacing, border = 0.5 * (total - black) * cell;
    for (long y = 0; y < H; y++) {
        double by = (y + 0.5) / ppm - oy; /* board frame, metres */
        for (long x = 0; x < W; x++) {
            double bx = (x + 0.5) / ppm - ox;
            uint8_t v = 255;
            if (b->type == POISE_BOARD_CHESSBOARD) {
                /* square (i, j) with i, j in [-1, cols-1] x [-1, rows-1]; (-1,-1) black */
                double fi = floor(bx / b->square), fj = floor(by / b->square);
                if (fi >= -1 && fi <= b->cols - 1 && fj >= -1 && fj <= b->rows - 1)
                    v = (((long)fi + (long)fj) & 1) ? 255 : 0;
            } else {
                long c = (long)floor((bx + border) / pitch), r = (long)floor((by + border) / pitch);
                if (c >= 0 && c < b->cols && r >= 0 && r < b->rows) {
                    /* cell inside the tag bitmap, which starts `border` before the
                     * black square */
                    double u = bx - c * pitch + border, w = by - r * pitch + border;
                    long cx = (long)floor(u / cell), cy = (long)floor(w / cell);
                    if (cx >= 0 && cx < total && cy >= 0 && cy < total) {
                        const poise_image *bm = &bitmaps[r * b->cols + c];
                        v = bm->data[cy * bm->stride + cx];
                    }
                }
            }
            out->data[y * W + x] = v;
        }
    }
    if (bitmaps)
        for (int i = 0; i < b->rows * b->cols; i++)
            poise_image_free(&bitmaps[i]);
    free(bitmaps);
    return 0;
}
