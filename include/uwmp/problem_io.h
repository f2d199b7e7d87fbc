/* The problem file (../shared/docs/problem-format.md): one scene and one
 * plan request in plain text. Strict: every error names the file, the line,
 * the key and what was expected, and nothing is planned from a bad file. */
#ifndef UWMP_PROBLEM_IO_H
#define UWMP_PROBLEM_IO_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "uwmp/request.h"
#include "uwmp/scene.h"

#define UWMP_PROBLEM_VERSION 1
#define UWMP_PROBLEM_MAX_KEYS 96 /* room for the line of every singular key */

typedef struct {
    uwmp_scene_t scene;
    uwmp_request_t request;
    /* How start and goal were given, so that writing keeps the form. */
    bool start_as_cube, goal_as_cube;
    int32_t start_cube[3], goal_cube[3];
    /* Source lines, for error messages (0 = not from a file). */
    int32_t line_of_box[UWMP_MAX_SCENE_BOXES];
    int32_t line_of_cube[UWMP_MAX_SCENE_CUBES];
    int32_t line_of_key[UWMP_PROBLEM_MAX_KEYS]; /* uwmp_problem_key_line */
} uwmp_problem_t;

typedef struct {
    char file[256];
    long line;    /* 1-based; 0 when the error is not on one line */
    char key[32]; /* the key of that line, or the missing key */
    char message[200];
} uwmp_parse_error_t;

/* Parse a problem from a stream; name is used in errors. Returns 0, or -1
 * with err filled. The problem is fully validated (scene and request). */
int uwmp_problem_read(FILE *in, const char *name, uwmp_problem_t *problem, uwmp_parse_error_t *err);
/* path "-" reads standard input (named "stdin" in errors). A leading UTF-8
 * byte order mark is skipped. */
int uwmp_problem_load(const char *path, uwmp_problem_t *problem, uwmp_parse_error_t *err);

/* The line on which a singular key (e.g. "start_joints") was given; 0 when
 * it was not given or the key is unknown. For errors found after reading,
 * such as a plan's bad_request naming its field. */
long uwmp_problem_key_line(const uwmp_problem_t *problem, const char *key);

/* Write a problem that uwmp_problem_read gives back identically. Every
 * key is written, settings included. Returns 0, or -1 on a write error. */
int uwmp_problem_write(FILE *out, const uwmp_problem_t *problem);

/* A settings file (uwmpd --settings): the first line 'uwmp-settings 1',
 * then any of the setting keys of a problem file (the rows of request.h's
 * UWMP_SETTINGS) and ga_mode, in the problem file's syntax; keys not given
 * keep their defaults. Returns 0, or -1 with err filled (file:line: key). */
#define UWMP_SETTINGS_VERSION 1
int uwmp_settings_read(FILE *in, const char *name, uwmp_settings_t *settings, uwmp_parse_error_t *err);
int uwmp_settings_load(const char *path, uwmp_settings_t *settings, uwmp_parse_error_t *err);

/* "file:line: key: message" (the form of every problem-file error), with
 * control characters shown as \xNN. */
void uwmp_parse_error_format(const uwmp_parse_error_t *err, char *buf, size_t size);

#endif /* UWMP_PROBLEM_IO_H */
