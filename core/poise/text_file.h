/* Whole files read into memory: the one reader behind every loader that takes
 * a whole outside file before parsing it (JSON configs, layouts, scenes, rig
 * maps, shape sets, shape-solver parameters, edits, boards), so each names the
 * file and the system's reason in the same words. The BVH and track readers
 * stream their files and say the same with strerror. */
#ifndef POISE_TEXT_FILE_H
#define POISE_TEXT_FILE_H

#include <stddef.h>

#include "poise/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Reads all of path into *text (malloc'ed, NUL-terminated after its *len bytes;
 * the caller frees it). max_bytes > 0 refuses a longer file (a loader's sanity
 * bound on what its format can hold); 0 takes any length. On failure *text is
 * NULL and err is one of "<path>: cannot open: <reason>", "<path>: read error:
 * <reason>" (a directory gives "Is a directory" here), "<path>: larger than N
 * bytes" or "<path>: out of memory". */
int poise_text_file_read(const char *path, size_t max_bytes, char **text, size_t *len,
                         poise_error *err);

#ifdef __cplusplus
}
#endif

#endif
