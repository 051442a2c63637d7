/* Replays every fuzz regression and seed file through the harness of its parser
 * (tests/fuzz/fuzz_<parser>.c, included here verbatim), so what the fuzzers
 * found stays fixed in the ordinary build: every file in tests/fuzz/regressions/<parser>/
 * for the JSON, canonical-BVH, board and track-file readers, the .bvh files of tests/bvh-malformed
 * for the BVH reader. Each file runs in a child process (fork): a harness checks its parser's
 * contract with abort(), so a child killed by a signal is a failed check naming the file, and the
 * other files still run. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"
#include "poise/text_file.h"

#define LLVMFuzzerTestOneInput replay_bvh
#include "../fuzz/fuzz_bvh.c"
#undef LLVMFuzzerTestOneInput

#define LLVMFuzzerTestOneInput replay_rig
#include "../fuzz/fuzz_rig.c"
#undef LLVMFuzzerTestOneInput

#define LLVMFuzzerTestOneInput replay_layout
#include "../fuzz/fuzz_layout.c"
#undef LLVMFuzzerTestOneInput

#define LLVMFuzzerTestOneInput replay_scene
#include "../fuzz/fuzz_scene.c"
#undef LLVMFuzzerTestOneInput

#define LLVMFuzzerInitialize init_shape_set
#define LLVMFuzzerTestOneInput replay_shape_set
#include "../fuzz/fuzz_shape_set.c"
#undef LLVMFuzzerInitialize
#undef LLVMFuzzerTestOneInput

#define LLVMFuzzerInitialize init_shape_params
#define LLVMFuzzerTestOneInput replay_shape_params
#include "../fuzz/fuzz_shape_params.c"
#undef LLVMFuzzerInitialize
#undef LLVMFuzzerTestOneInput

#define LLVMFuzzerInitialize init_rigmap
#define LLVMFuzzerTestOneInput replay_rigmap
#include "../fuzz/fuzz_rigmap.c"
#undef LLVMFuzzerInitialize
#undef LLVMFuzzerTestOneInput

#define LLVMFuzzerInitialize init_canonical_bvh
#define LLVMFuzzerTestOneInput replay_canonical_bvh
#include "../fuzz/fuzz_canonical_bvh.c"
#undef LLVMFuzzerInitialize
#undef LLVMFuzzerTestOneInput

#define LLVMFuzzerInitialize init_edit
#define LLVMFuzzerTestOneInput replay_edit
#include "../fuzz/fuzz_edit.c"
#undef LLVMFuzzerInitialize
#undef LLVMFuzzerTestOneInput

#define LLVMFuzzerTestOneInput replay_board
#include "../fuzz/fuzz_board.c"
#undef LLVMFuzzerTestOneInput

#define LLVMFuzzerTestOneInput replay_tracks
#include "../fuzz/fuzz_tracks.c"
#undef LLVMFuzzerTestOneInput

typedef struct harness {
    const char *name; /* parser */
    const char *dir;  /* folder under the source tree */
    const char *ext;  /* only files ending so (NULL: all) */
    int (*init)(int *, char ***);
    int (*one)(const uint8_t *, size_t);
    int min_files; /* at least this many files must be there */
} harness;

static const harness harnesses[] = {
    {"bvh", "tests/bvh-malformed", ".bvh", NULL, replay_bvh, 40},
    {"rig", "tests/fuzz/regressions/rig", NULL, NULL, replay_rig, 5},
    {"layout", "tests/fuzz/regressions/layout", NULL, NULL, replay_layout, 5},
    {"scene", "tests/fuzz/regressions/scene", NULL, NULL, replay_scene, 3},
    {"shape_set", "tests/fuzz/regressions/shape_set", NULL, init_shape_set, replay_shape_set, 8},
    {"shape_params", "tests/fuzz/regressions/shape_params", NULL, init_shape_params,
     replay_shape_params, 3},
    {"rigmap", "tests/fuzz/regressions/rigmap", NULL, init_rigmap, replay_rigmap, 4},
    {"canonical_bvh", "tests/fuzz/regressions/canonical_bvh", NULL, init_canonical_bvh,
     replay_canonical_bvh, 3},
    {"edit", "tests/fuzz/regressions/edit", NULL, init_edit, replay_edit, 3},
    {"board", "tests/fuzz/regressions/board", NULL, NULL, replay_board, 2},
    {"tracks", "tests/fuzz/regressions/tracks", NULL, NULL, replay_tracks, 5},
};

static int by_name(const void *a, const void *b) {
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* A file's bytes in a buffer of exactly their size, as libFuzzer hands an
 * input over (so the sanitizers catch a harness reading past its end); NULL
 * on failure. */
static uint8_t *read_input(const char *path, size_t *size) {
    char *text;
    if (poise_text_file_read(path, 0, &text, size, NULL)) return NULL;
    uint8_t *data = malloc(*size ? *size : 1);
    if (data) memcpy(data, text, *size);
    free(text);
    return data;
}

/* Runs the harness on one file in a child; 0 when the child exited normally. */
static int replay(const harness *h, const char *path, int *status_out) {
    fflush(stdout);
    fflush(stderr);
    pid_t pid = fork();
    if (pid < 0) return -1;
    if (pid == 0) {
        size_t size = 0;
        uint8_t *data = read_input(path, &size);
        if (!data) _exit(2);
        if (h->init) h->init(NULL, NULL);
        h->one(data, size);
        free(data);
        _exit(0);
    }
    int status = 0;
    if (waitpid(pid, &status, 0) != pid) return -1;
    *status_out = status;
    return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? 0 : -1;
}

int main(void) {
    const char *src = check_env("POISE_SOURCE_DIR");
    int total = 0;
    for (size_t i = 0; i < sizeof harnesses / sizeof harnesses[0]; i++) {
        const harness *h = &harnesses[i];
        char dir[4096];
        snprintf(dir, sizeof dir, "%s/%s", src, h->dir);
        DIR *d = opendir(dir);
        CHECK(d != NULL, "cannot open %s", dir);
        if (!d) continue;
        char *names[512];
        int n = 0;
        struct dirent *e;
        while ((e = readdir(d)) && n < 512) {
            size_t len = strlen(e->d_name), el = h->ext ? strlen(h->ext) : 0;
            if (e->d_name[0] == '.') continue;
            if (h->ext && (len < el || strcmp(e->d_name + len - el, h->ext))) continue;
            names[n++] = strdup(e->d_name);
        }
        closedir(d);
        qsort(names, (size_t)n, sizeof *names, by_name);
        int failed = 0, findings = 0;
        for (int k = 0; k < n; k++) {
            char path[8192];
            snprintf(path, sizeof path, "%s/%s", dir, names[k]);
            int status = 0;
            int rc = replay(h, path, &status);
            CHECK(rc == 0, "%s: harness %s %s (status 0x%x)", path, h->name,
                  WIFSIGNALED(status) ? "killed by a signal (a contract check failed)"
                                      : "exited abnormally",
                  (unsigned)status);
            failed += rc != 0;
            findings += !strncmp(names[k], "fuzz-", 5);
            free(names[k]);
        }
        CHECK(n >= h->min_files, "%s: %d files, expected at least %d", dir, n, h->min_files);
        check_note("%-13s %3d files replayed (%d past fuzz findings), %d failed", h->name, n,
                   findings, failed);
        total += n;
    }
    check_note("%d files through %d parser harnesses", total,
               (int)(sizeof harnesses / sizeof harnesses[0]));
    return check_done();
}
