/* poise_text_file_read, the reader behind every loader of an outside text file:
 * a file's bytes come back exactly (a NUL inside included, and one after them),
 * across the reader's buffer growth; an empty file is an empty text; and each
 * failure names the file and the reason: a missing file, a directory, a file
 * over the caller's bound. The loaders built on it (layout, scene, board,
 * shape-solver parameters) give the same words. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "poise/board.h"
#include "poise/shape_solver.h"
#include "poise/text_file.h"
#include "layout.h"
#include "scene.h"

static int write_bytes(const char *path, const char *bytes, size_t n) {
    FILE *fp = fopen(path, "wb");
    if (!fp) return -1;
    size_t put = fwrite(bytes, 1, n, fp);
    return fclose(fp) == 0 && put == n ? 0 : -1;
}

int main(void) {
    const char *tmp = check_env("POISE_TMP");
    poise_error err;
    char *text;
    size_t len;

    /* 200,001 bytes: past the first 64 KiB buffer twice, a NUL at 1000. */
    size_t n = 200001;
    char *bytes = malloc(n);
    for (size_t i = 0; i < n; i++)
        bytes[i] = (char)('a' + i % 26);
    bytes[1000] = '\0';
    const char *big = check_path(tmp, "text_file_big.txt");
    CHECK(write_bytes(big, bytes, n) == 0, "cannot write %s", big);
    CHECK(poise_text_file_read(big, 0, &text, &len, &err) == 0, "read: %s", err.message);
    if (text) {
        CHECK(len == n, "length %zu, want %zu", len, n);
        CHECK(len == n && memcmp(text, bytes, n) == 0, "bytes differ");
        CHECK(text[len] == '\0', "no NUL after the text");
        check_note("%zu bytes read back exactly", len);
        free(text);
    }
    /* The caller's bound: one byte under the length is refused, the length is not. */
    CHECK(poise_text_file_read(big, n - 1, &text, &len, &err) != 0 && text == NULL,
          "a file over the bound was read");
    CHECK(strstr(err.message, big) && strstr(err.message, "larger than 200000 bytes"),
          "bound message: %s", err.message);
    CHECK(poise_text_file_read(big, n, &text, &len, &err) == 0 && len == n,
          "a file at the bound was refused: %s", err.message);
    free(text);
    free(bytes);

    const char *empty = check_path(tmp, "text_file_empty.txt");
    CHECK(write_bytes(empty, "", 0) == 0, "cannot write %s", empty);
    CHECK(poise_text_file_read(empty, 0, &text, &len, &err) == 0 && len == 0 && text &&
              text[0] == '\0',
          "empty file: %s", err.message);
    free(text);

    const char *missing = check_path(tmp, "text_file_missing.txt");
    remove(missing);
    CHECK(poise_text_file_read(missing, 0, &text, &len, &err) != 0 && text == NULL,
          "a missing file was read");
    CHECK(strstr(err.message, missing) && strstr(err.message, "cannot open: No such file"),
          "missing file message: %s", err.message);
    check_note("missing: %s", err.message);

    CHECK(poise_text_file_read(tmp, 0, &text, &len, &err) != 0 && text == NULL,
          "a directory was read");
    CHECK(strstr(err.message, tmp) && strstr(err.message, "Is a directory"),
          "directory message: %s", err.message);
    check_note("directory: %s", err.message);

    /* Loaders say the same. */
    poise_board board;
    CHECK(poise_board_load(missing, &board, &err) != 0 &&
              strstr(err.message, "cannot open: No such file"),
          "board: %s", err.message);
    poise_scene scene;
    CHECK(poise_scene_load(tmp, &scene, &err) != 0 && strstr(err.message, "Is a directory"),
          "scene: %s", err.message);
    poise_shape_params params;
    memset(&params, 0, sizeof params);
    CHECK(poise_shape_params_load(missing, &params, &err) != 0 &&
              strstr(err.message, "cannot open: No such file"),
          "shape parameters: %s", err.message);
    poise_layout layout;
    CHECK(poise_layout_load(missing, &layout, &err) != 0 &&
              strstr(err.message, "cannot open: No such file"),
          "layout: %s", err.message);
    return check_done();
}
