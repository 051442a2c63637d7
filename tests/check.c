#include "check.h"

#include <stdarg.h>
#include <stdlib.h>

int check_failures = 0;
int check_count = 0;

void check_note(const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    printf("note: ");
    vprintf(fmt, ap);
    printf("\n");
    va_end(ap);
    fflush(stdout);
}

int check_done(void) {
    printf("%d checks: %d passed, %d failed\n", check_count, check_count - check_failures,
           check_failures);
    return check_failures ? 1 : 0;
}

const char *check_env(const char *name) {
    const char *v = getenv(name);
    if (!v || !*v) {
        fprintf(stderr, "test environment variable %s is not set (run through ctest)\n", name);
        exit(2);
    }
    return v;
}

const char *check_path(const char *dir, const char *rel) {
    static char buf[8][4096];
    static int next = 0;
    char *b = buf[next];
    next = (next + 1) % 8;
    snprintf(b, sizeof buf[0], "%s/%s", dir, rel);
    return b;
}

int check_read_tag_reference(const char *path, check_ref_tag *refs, int max) {
    FILE *fp = fopen(path, "r");
    if (!fp) return -1;
    int n = 0;
    char line[512];
    while (n < max && fgets(line, sizeof line, fp)) {
        check_ref_tag *r = &refs[n];
        if (sscanf(line, "%d, (%lf %lf), (%lf %lf), (%lf %lf), (%lf %lf)", &r->id, &r->c[0][0],
                   &r->c[0][1], &r->c[1][0], &r->c[1][1], &r->c[2][0], &r->c[2][1], &r->c[3][0],
                   &r->c[3][1]) == 9)
            n++;
    }
    fclose(fp);
    return n;
}
