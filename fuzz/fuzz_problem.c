/* libFuzzer: the problem-file parser (uwmp_problem_read) over fmemopen.
 * Any input must give 0 or -1 with a formatted error, never a crash or a
 * sanitizer report; an accepted problem must write and read back to the
 * identical scene and request (README: --write is exact). */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "uwmp/problem_io.h"

static uwmp_problem_t p1, p2;
static char out[1 << 20];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0 || size > (1 << 16))
        return 0;
    FILE *in = fmemopen((void *)data, size, "r");
    if (!in)
        return 0;
    uwmp_parse_error_t err;
    memset(&p1, 0, sizeof p1);
    const int rc = uwmp_problem_read(in, "fuzz", &p1, &err);
    fclose(in);
    if (rc != 0) {
        char msg[700];
        uwmp_parse_error_format(&err, msg, sizeof msg);
        if (rc != -1 || msg[0] == 0)
            abort();
        return 0;
    }
    /* Round trip. */
    FILE *w = fmemopen(out, sizeof out, "w");
    if (!w)
        return 0;
    const int wrc = uwmp_problem_write(w, &p1);
    const long n = ftell(w);
    fclose(w);
    if (wrc != 0 || n <= 0 || n >= (long)sizeof out)
        return 0; /* did not fit the buffer: not a finding */
    FILE *r = fmemopen(out, (size_t)n, "r");
    memset(&p2, 0, sizeof p2);
    if (uwmp_problem_read(r, "written", &p2, &err) != 0) {
        fprintf(stderr, "written problem does not read back: line %ld: %s: %s\n%.*s\n", err.line,
                err.key, err.message, (int)n, out);
        abort();
    }
    fclose(r);
    const uwmp_scene_t *a = &p1.scene, *b = &p2.scene;
    if (memcmp(&p1.request, &p2.request, sizeof p1.request) ||
        memcmp(a, b, offsetof(uwmp_scene_t, boxes)) || a->num_boxes != b->num_boxes ||
        memcmp(a->boxes, b->boxes, (size_t)a->num_boxes * sizeof a->boxes[0]) ||
        a->num_cubes != b->num_cubes ||
        memcmp(a->cubes, b->cubes, (size_t)a->num_cubes * sizeof a->cubes[0])) {
        fprintf(stderr, "written problem reads back different:\n%.*s\n", (int)n, out);
        abort();
    }
    return 0;
}
