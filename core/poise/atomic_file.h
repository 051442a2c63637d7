/* Atomic output files: write to "<path>.tmp.<pid>" then rename over <path>, so a
 * failed or interrupted run never leaves a half-written file where a good one was.
 *
 *   poise_atomic_file af;
 *   if (poise_atomic_open(&af, path, err)) return -1;
 *   fprintf(af.fp, ...);
 *   return poise_atomic_commit(&af, err);   // or poise_atomic_abort(&af) on error
 */
#ifndef POISE_ATOMIC_FILE_H
#define POISE_ATOMIC_FILE_H

#include <stdio.h>

#include "poise/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct poise_atomic_file {
    FILE *fp;       /* write here */
    char *path;     /* final path (owned) */
    char *tmp_path; /* temporary path (owned) */
} poise_atomic_file;

/* Opens the temporary file next to path. 0 on success; on failure err names path. */
int poise_atomic_open(poise_atomic_file *af, const char *path, poise_error *err);
/* Flushes, fsyncs, closes and renames over the final path. On any failure the
 * temporary file is removed, the old file at path is untouched, and err says why.
 * Frees af's strings either way. */
int poise_atomic_commit(poise_atomic_file *af, poise_error *err);
/* Closes and removes the temporary file; the old file is untouched. */
void poise_atomic_abort(poise_atomic_file *af);

/* Whether a file can be created beside path: path must not be a directory,
 * and its temporary file is created and removed (path itself is not
 * touched). For commands that work long before they write: a bad output
 * path fails before the work, not after it. It cannot promise the final
 * rename (a file at path the directory forbids replacing). 0 if it can;
 * else err names path and why. */
int poise_atomic_probe(const char *path, poise_error *err);

/* Writes a whole buffer atomically. */
int poise_atomic_write(const char *path, const void *data, size_t len, poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
