#define _POSIX_C_SOURCE 200809L
#include "poise/atomic_file.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char *dup_printf(const char *a, const char *b, long n) {
    size_t len = strlen(a) + strlen(b) + 32;
    char *s = malloc(len);
    if (s) snprintf(s, len, "%s%s%ld", a, b, n);
    return s;
}

int poise_atomic_open(poise_atomic_file *af, const char *path, poise_error *err) {
    memset(af, 0, sizeof *af);
    af->path = strdup(path);
    af->tmp_path = dup_printf(path, ".tmp.", (long)getpid());
    if (!af->path || !af->tmp_path) {
        poise_atomic_abort(af);
        return poise_error_set(err, "%s: out of memory", path);
    }
    af->fp = fopen(af->tmp_path, "wb");
    if (!af->fp) {
        int e = errno;
        poise_atomic_abort(af);
        return poise_error_set(err, "%s: cannot write: %s", path, strerror(e));
    }
    return 0;
}

static void release(poise_atomic_file *af) {
    free(af->path);
    free(af->tmp_path);
    af->path = af->tmp_path = NULL;
    af->fp = NULL;
}

int poise_atomic_commit(poise_atomic_file *af, poise_error *err) {
    int bad = ferror(af->fp);
    if (fflush(af->fp) != 0) bad = 1;
    if (!bad && fsync(fileno(af->fp)) != 0) bad = 1;
    int e = errno;
    if (fclose(af->fp) != 0) bad = 1, e = errno;
    af->fp = NULL;
    if (bad) {
        remove(af->tmp_path);
        poise_error_set(err, "%s: write failed: %s", af->path, strerror(e));
        release(af);
        return -1;
    }
    if (rename(af->tmp_path, af->path) != 0) {
        e = errno;
        remove(af->tmp_path);
        poise_error_set(err, "%s: cannot replace: %s", af->path, strerror(e));
        release(af);
        return -1;
    }
    release(af);
    return 0;
}

void poise_atomic_abort(poise_atomic_file *af) {
    if (af->fp) fclose(af->fp);
    if (af->tmp_path) remove(af->tmp_path);
    release(af);
}

int poise_atomic_write(const char *path, const void *data, size_t len, poise_error *err) {
    poise_atomic_file af;
    if (poise_atomic_open(&af, path, err)) return -1;
    if (len && fwrite(data, 1, len, af.fp) != len) {
        poise_atomic_abort(&af);
        return poise_error_set(err, "%s: write failed", path);
    }
    return poise_atomic_commit(&af, err);
}

int poise_atomic_probe(const char *path, poise_error *err) {
    struct stat st;
    if (stat(path, &st) == 0 && S_ISDIR(st.st_mode))
        return poise_error_set(err, "%s: is a directory, not a file", path);
    poise_atomic_file af;
    if (poise_atomic_open(&af, path, err)) return -1;
    poise_atomic_abort(&af);
    return 0;
}
