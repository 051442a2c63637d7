#include "poise/text_file.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int poise_text_file_read(const char *path, size_t max_bytes, char **text, size_t *len,
                         poise_error *err) {
    *text = NULL, *len = 0;
    FILE *fp = fopen(path, "rb");
    if (!fp) return poise_error_set(err, "%s: cannot open: %s", path, strerror(errno));
    char *buf = NULL;
    size_t n = 0, cap = 0;
    int rc = 0;
    for (;;) {
        if (n + 1 >= cap) { /* room for at least one byte and the NUL */
            size_t bigger = cap ? 2 * cap : 65536;
            char *nb = realloc(buf, bigger);
            if (!nb) {
                rc = poise_error_set(err, "%s: out of memory", path);
                break;
            }
            buf = nb, cap = bigger;
        }
        size_t got = fread(buf + n, 1, cap - 1 - n, fp);
        n += got;
        if (max_bytes > 0 && n > max_bytes) {
            rc = poise_error_set(err, "%s: larger than %zu bytes", path, max_bytes);
            break;
        }
        if (got == 0) {
            if (ferror(fp)) rc = poise_error_set(err, "%s: read error: %s", path, strerror(errno));
            break;
        }
    }
    fclose(fp);
    if (rc) {
        free(buf);
        return rc;
    }
    buf[n] = '\0';
    *text = buf, *len = n;
    return 0;
}
