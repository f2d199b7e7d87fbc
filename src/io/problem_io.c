/* Problem-file parser and writer (../shared/docs/problem-format.md). */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "uwmp/problem_io.h"
#include "uwmp/text.h"

#define MAX_TOKENS 16

typedef enum { NUMBERS, INTEGERS, SEED, WORD, FLAG } value_kind_t;

/* Every key of the format: how many values, of what kind, and whether it
 * may repeat. The order is the order the writer uses. */
typedef enum {
    K_CUBE_MM,
    K_BOUNDS,
    K_BASE_POSE,
    K_CURRENT,
    K_DENSITY,
    K_BOX,
    K_CUBE,
    K_START_CUBE,
    K_START_MM,
    K_GOAL_CUBE,
    K_GOAL_MM,
    K_START_RPY,
    K_GOAL_RPY,
    K_START_JOINTS,
    K_SEED,
    K_DEADLINE,
    K_GA_MODE,
    K_COUNT
} key_id_t;
/* The settings' keys (population, ..., posture_search) are the rows of
 * request.h's one table (UWMP_SETTINGS), read and written from it. */

typedef struct {
    const char *name;
    int count;
    value_kind_t kind;
    bool repeatable;
    const char *meaning; /* for "expected ..." */
} key_spec_t;

static const key_spec_t keys[K_COUNT] = {
    [K_CUBE_MM] = {"cube_mm", 1, NUMBERS, false, "the cube edge in mm"},
    [K_BOUNDS] = {"bounds_mm", 6, NUMBERS, false, "min x y z, max x y z in mm"},
    [K_BASE_POSE] = {"base_pose", 6, NUMBERS, false, "x y z mm, roll pitch yaw rad"},
    [K_CURRENT] = {"current_mps", 3, NUMBERS, false, "the water current x y z in m/s"},
    [K_DENSITY] = {"fluid_density", 1, NUMBERS, false, "kg/m^3"},
    [K_BOX] = {"box_mm", 6, NUMBERS, true, "min x y z, max x y z in mm"},
    [K_CUBE] = {"cube", 3, INTEGERS, true, "integer cube indices i j k"},
    [K_START_CUBE] = {"start_cube", 3, INTEGERS, false, "integer cube indices i j k"},
    [K_START_MM] = {"start_mm", 3, NUMBERS, false, "x y z in mm"},
    [K_GOAL_CUBE] = {"goal_cube", 3, INTEGERS, false, "integer cube indices i j k"},
    [K_GOAL_MM] = {"goal_mm", 3, NUMBERS, false, "x y z in mm"},
    [K_START_RPY] = {"start_rpy", 3, NUMBERS, false, "roll pitch yaw in rad"},
    [K_GOAL_RPY] = {"goal_rpy", 3, NUMBERS, false, "roll pitch yaw in rad"},
    [K_START_JOINTS] = {"start_joints", UWMP_MAX_JOINTS, NUMBERS, false, "joint angles in rad"},
    [K_SEED] = {"seed", 1, SEED, false, "an integer in 0..9223372036854775807"},
    [K_DEADLINE] = {"deadline_ms", 1, NUMBERS, false, "milliseconds"},
    [K_GA_MODE] = {"ga_mode", 1, WORD, false, "paper or tuned (the preset of the ga_* options)"},
};

static const char *const ga_mode_words[] = {"paper", "tuned", NULL};

typedef struct {
    const char *name;
    long line;
    long line_of[K_COUNT]; /* where each singular key was given */
    long line_of_setting[UWMP_SETTINGS_COUNT];
    bool settings_only;        /* a settings file: setting keys and ga_mode only */
    int ga_mode;               /* -1 none, 0 paper, 1 tuned */
    uwmp_problem_t *p;         /* a problem file's target; NULL for a settings file */
    uwmp_settings_t *settings; /* where the setting keys go: p->request.settings, or a settings file's */
    uwmp_parse_error_t *err;
} parser_t;

#if defined(__GNUC__)
__attribute__((format(printf, 4, 5)))
#endif
static int
fail(parser_t *ps, long line, const char *key, const char *fmt, ...)
{
    uwmp_parse_error_t *e = ps->err;
    snprintf(e->file, sizeof e->file, "%s", ps->name);
    e->line = line;
    snprintf(e->key, sizeof e->key, "%s", key);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->message, sizeof e->message, fmt, ap);
    va_end(ap);
    return -1;
}

/* s with every control character as \xNN, so that an echoed line cannot
 * drive the terminal; into out[size]. */
static const char *escape_controls(const char *s, char *out, size_t size)
{
    size_t n = 0;
    for (const unsigned char *c = (const unsigned char *)s; *c && n + 5 < size; c++) {
        if (*c < 0x20 || *c == 0x7f)
            n += (size_t)snprintf(out + n, size - n, "\\x%02x", *c);
        else
            out[n++] = (char)*c;
    }
    out[n] = '\0';
    return out;
}

void uwmp_parse_error_format(const uwmp_parse_error_t *e, char *buf, size_t size)
{
    char file[4 * sizeof e->file], key[4 * sizeof e->key], message[4 * sizeof e->message];
    escape_controls(e->file, file, sizeof file);
    escape_controls(e->key, key, sizeof key);
    escape_controls(e->message, message, sizeof message);
    if (e->line > 0)
        snprintf(buf, size, "%s:%ld: %s: %s", file, e->line, key, message);
    else
        snprintf(buf, size, "%s: %s: %s", file, key, message);
}

/* ---- values ---- */

/* A finite decimal number, the whole token. No hex, no nan, no inf. */
static int parse_number(parser_t *ps, const char *key, const char *tok, int i, double *out)
{
    const char *t = tok + (*tok == '+' || *tok == '-');
    const bool decimal = (isdigit((unsigned char)t[0]) || (t[0] == '.' && isdigit((unsigned char)t[1])));
    if (!decimal || strpbrk(tok, "xXpP"))
        return fail(ps, ps->line, key, "value %d: '%s' is not a finite decimal number", i + 1, tok);
    char *end = NULL;
    errno = 0;
    const double v = strtod(tok, &end);
    if (*end != '\0')
        return fail(ps, ps->line, key, "value %d: '%s' is not a finite decimal number", i + 1, tok);
    if (errno == ERANGE || !isfinite(v))
        return fail(ps, ps->line, key, "value %d: '%s' is out of the range of a double", i + 1, tok);
    *out = v;
    return 0;
}

static int parse_integer(parser_t *ps, const char *key, const char *tok, int i, long long lo,
                         long long hi, long long *out)
{
    const char *t = tok + (*tok == '+' || *tok == '-');
    for (const char *c = t; *c; c++)
        if (!isdigit((unsigned char)*c))
            return fail(ps, ps->line, key, "value %d: '%s' is not an integer", i + 1, tok);
    if (!*t)
        return fail(ps, ps->line, key, "value %d: '%s' is not an integer", i + 1, tok);
    errno = 0;
    const long long v = strtoll(tok, NULL, 10);
    if (errno == ERANGE || v < lo || v > hi)
        return fail(ps, ps->line, key, "value %d: %s is outside %lld..%lld", i + 1, tok, lo, hi);
    *out = v;
    return 0;
}

/* ---- applying one line ---- */

static void set3(double dst[3], const double v[])
{
    memcpy(dst, v, 3 * sizeof v[0]);
}

static int apply(parser_t *ps, key_id_t k, char **tok, int ntok)
{
    const key_spec_t *spec = &keys[k];
    double v[MAX_TOKENS] = {0};
    long long n[MAX_TOKENS] = {0};
    if (ntok != spec->count)
        return fail(ps, ps->line, spec->name, "expected %d number%s (%s), got %d", spec->count,
                    spec->count == 1 ? "" : "s", spec->meaning, ntok);
    int word = -1;
    if (spec->kind == WORD) {
        for (int w = 0; ga_mode_words[w]; w++) /* the one WORD key beyond the settings */
            if (strcmp(tok[0], ga_mode_words[w]) == 0)
                word = w;
        if (word < 0)
            return fail(ps, ps->line, spec->name, "'%s', expected %s", tok[0], spec->meaning);
    }
    for (int i = 0; i < ntok && spec->kind != WORD; i++) {
        int rc = 0;
        if (spec->kind == FLAG) {
            if (strcmp(tok[i], "0") && strcmp(tok[i], "1"))
                return fail(ps, ps->line, spec->name, "'%s', expected 0 or 1", tok[i]);
            n[i] = tok[i][0] == '1';
            continue;
        }
        if (spec->kind == NUMBERS)
            rc = parse_number(ps, spec->name, tok[i], i, &v[i]);
        else if (spec->kind == SEED)
            rc = parse_integer(ps, spec->name, tok[i], i, 0, INT64_MAX, &n[i]);
        else if (k == K_CUBE || k == K_START_CUBE || k == K_GOAL_CUBE)
            rc = parse_integer(ps, spec->name, tok[i], i, INT32_MIN, INT32_MAX, &n[i]);
        else
            rc = parse_integer(ps, spec->name, tok[i], i, 0, INT32_MAX, &n[i]);
        if (rc)
            return rc;
    }
    if (k == K_GA_MODE) { /* the one key beyond the settings that a settings file holds */
        ps->ga_mode = word;
        return 0;
    }
    uwmp_scene_t *s = &ps->p->scene;
    uwmp_request_t *r = &ps->p->request;
    switch (k) {
    case K_CUBE_MM: s->cube_mm = v[0]; break;
    case K_BOUNDS:
        set3(s->bounds_min_mm, v);
        set3(s->bounds_max_mm, v + 3);
        break;
    case K_BASE_POSE: memcpy(s->base_pose, v, sizeof s->base_pose); break;
    case K_CURRENT: set3(s->current_mps, v); break;
    case K_DENSITY: s->fluid_density = v[0]; break;
    case K_BOX:
        if (s->num_boxes >= UWMP_MAX_SCENE_BOXES)
            return fail(ps, ps->line, spec->name, "more than %d boxes (UWMP_MAX_SCENE_BOXES)",
                        UWMP_MAX_SCENE_BOXES);
        set3(s->boxes[s->num_boxes].min_mm, v);
        set3(s->boxes[s->num_boxes].max_mm, v + 3);
        ps->p->line_of_box[s->num_boxes++] = (int32_t)ps->line;
        break;
    case K_CUBE:
        if (s->num_cubes >= UWMP_MAX_SCENE_CUBES)
            return fail(ps, ps->line, spec->name, "more than %ld cubes (UWMP_MAX_SCENE_CUBES)",
                        (long)UWMP_MAX_SCENE_CUBES);
        for (int a = 0; a < 3; a++)
            s->cubes[s->num_cubes][a] = (int32_t)n[a];
        ps->p->line_of_cube[s->num_cubes++] = (int32_t)ps->line;
        break;
    case K_START_CUBE:
    case K_GOAL_CUBE: {
        int32_t *c = k == K_START_CUBE ? ps->p->start_cube : ps->p->goal_cube;
        for (int a = 0; a < 3; a++)
            c[a] = (int32_t)n[a];
        *(k == K_START_CUBE ? &ps->p->start_as_cube : &ps->p->goal_as_cube) = true;
        break;
    }
    case K_START_MM: set3(r->start_mm, v); break;
    case K_GOAL_MM: set3(r->goal_mm, v); break;
    case K_START_RPY: set3(r->start_rpy, v); break;
    case K_GOAL_RPY: set3(r->goal_rpy, v); break;
    case K_START_JOINTS:
        memcpy(r->start_joints, v, sizeof r->start_joints);
        r->has_start_joints = true;
        break;
    case K_SEED: r->seed = (uint64_t)n[0]; break;
    case K_DEADLINE:
        if (!(v[0] > 0.0 && v[0] <= UWMP_MAX_DEADLINE_US / 1000.0))
            return fail(ps, ps->line, spec->name, "%s ms, expected a value in (0, %d]", tok[0],
                        UWMP_MAX_DEADLINE_US / 1000);
        r->deadline_us = llround(v[0] * 1000.0);
        break;
    case K_GA_MODE:
    case K_COUNT: break;
    }
    return 0;
}

/* One line of a setting key: its values by the row's kind, then stored. */
static int apply_setting(parser_t *ps, const uwmp_setting_t *row, char **tok, int ntok)
{
    const int count = uwmp_setting_count(row);
    if (ntok != count)
        return fail(ps, ps->line, row->key, "expected %d number%s (%s), got %d", count,
                    count == 1 ? "" : "s", row->meaning, ntok);
    uwmp_settings_t *st = ps->settings;
    for (int i = 0; i < count; i++) {
        double v = 0.0;
        long long n = 0;
        switch (row->kind) {
        case UWMP_SETTING_WORD:
            if ((n = uwmp_setting_word(row, tok[i])) < 0)
                return fail(ps, ps->line, row->key, "'%s', expected %s", tok[i], row->meaning);
            v = (double)n;
            break;
        case UWMP_SETTING_FLAG:
            if (strcmp(tok[i], "0") && strcmp(tok[i], "1"))
                return fail(ps, ps->line, row->key, "'%s', expected 0 or 1", tok[i]);
            v = tok[i][0] == '1';
            break;
        case UWMP_SETTING_INT:
            if (parse_integer(ps, row->key, tok[i], i, 0, INT32_MAX, &n))
                return -1;
            v = (double)n;
            break;
        case UWMP_SETTING_REAL:
        case UWMP_SETTING_VEC3:
            if (parse_number(ps, row->key, tok[i], i, &v))
                return -1;
            break;
        }
        uwmp_setting_set(st, row, i, v);
    }
    return 0;
}

static int find_key(const char *name)
{
    for (int k = 0; k < K_COUNT; k++)
        if (strcmp(keys[k].name, name) == 0)
            return k;
    return -1;
}

/* ---- reading lines ---- */

typedef enum { LINE_OK, LINE_EOF, LINE_TOO_LONG, LINE_NUL } line_status_t;

/* One line into buf (UWMP_MAX_LINE + 1 bytes), without its newline and
 * without a trailing CR. An over-long line is consumed to its end. */
static line_status_t read_line(FILE *in, char *buf, int *read_errno)
{
    size_t len = 0;
    bool too_long = false, nul = false;
    int c;
    while ((c = getc(in)) != EOF && c != '\n') {
        if (c == '\0')
            nul = true;
        if (len < UWMP_MAX_LINE)
            buf[len++] = (char)c;
        else
            too_long = true;
    }
    if (c == EOF && ferror(in))
        *read_errno = errno;
    if (c == EOF && len == 0 && !too_long)
        return LINE_EOF;
    if (len > 0 && buf[len - 1] == '\r')
        len--;
    buf[len] = '\0';
    return nul ? LINE_NUL : too_long ? LINE_TOO_LONG : LINE_OK;
}

static int tokenize(char *line, char **tok, int max)
{
    char *hash = strchr(line, '#');
    if (hash)
        *hash = '\0';
    int n = 0;
    for (char *t = strtok(line, " \t\r\v\f"); t; t = strtok(NULL, " \t\r\v\f")) {
        if (n == max)
            return max + 1;
        tok[n++] = t;
    }
    return n;
}

/* The first line of a file: its format's name and version. */
typedef struct {
    const char *magic;
    int version;
} file_format_t;
static const file_format_t problem_format = {"uwmp-problem", UWMP_PROBLEM_VERSION};
static const file_format_t settings_format = {"uwmp-settings", UWMP_SETTINGS_VERSION};

static const file_format_t *format_of(const parser_t *ps)
{
    return ps->settings_only ? &settings_format : &problem_format;
}

static int read_version(parser_t *ps, char **tok, int ntok)
{
    const file_format_t *f = format_of(ps);
    char version[16];
    snprintf(version, sizeof version, "%d", f->version);
    if (strcmp(tok[0], f->magic) != 0)
        return fail(ps, ps->line, tok[0], "the first line must be '%s %d' (the format and its version)",
                    f->magic, f->version);
    if (ntok != 2 || strcmp(tok[1], version) != 0)
        return fail(ps, ps->line, f->magic, "unsupported version '%s', expected %d",
                    ntok > 1 ? tok[1] : "", f->version);
    return 0;
}

static int read_body_line(parser_t *ps, char **tok, int ntok)
{
    const int k = find_key(tok[0]);
    const uwmp_setting_t *row = uwmp_setting_find(tok[0]);
    if (row) {
        long *line_of = &ps->line_of_setting[row - uwmp_settings_table];
        if (*line_of)
            return fail(ps, ps->line, tok[0], "given twice (first on line %ld)", *line_of);
        *line_of = ps->line;
        return apply_setting(ps, row, tok + 1, ntok - 1);
    }
    if (k < 0 || (ps->settings_only && k != K_GA_MODE))
        return fail(ps, ps->line, tok[0],
                    ps->settings_only ? "not a setting key (a settings file holds the setting keys of a "
                                        "problem file and ga_mode)"
                                      : "unknown key");
    if (!keys[k].repeatable) {
        if (ps->line_of[k])
            return fail(ps, ps->line, tok[0], "given twice (first on line %ld)", ps->line_of[k]);
        const key_id_t twin = k == K_START_CUBE  ? K_START_MM
                              : k == K_START_MM  ? K_START_CUBE
                              : k == K_GOAL_CUBE ? K_GOAL_MM
                              : k == K_GOAL_MM   ? K_GOAL_CUBE
                                                 : K_COUNT;
        if (twin != K_COUNT && ps->line_of[twin])
            return fail(ps, ps->line, tok[0], "conflicts with %s on line %ld; give one of them",
                        keys[twin].name, ps->line_of[twin]);
        ps->line_of[k] = ps->line;
    }
    return apply(ps, (key_id_t)k, tok + 1, ntok - 1);
}

static int read_lines(parser_t *ps, FILE *in)
{
    char buf[UWMP_MAX_LINE + 1];
    char *tok[MAX_TOKENS];
    bool have_version = false;
    int read_errno = 0;
    for (;;) {
        const line_status_t st = read_line(in, buf, &read_errno);
        if (st == LINE_EOF)
            break;
        ps->line++;
        static const char bom[] = "\xef\xbb\xbf"; /* a UTF-8 byte order mark: skipped */
        if (ps->line == 1 && strncmp(buf, bom, 3) == 0)
            memmove(buf, buf + 3, strlen(buf + 3) + 1);
        if (st == LINE_NUL)
            return fail(ps, ps->line, "line", "contains a NUL byte; the file is not text");
        const int ntok = tokenize(buf, tok, MAX_TOKENS);
        if (st == LINE_TOO_LONG)
            return fail(ps, ps->line, ntok > 0 ? tok[0] : "line", "line longer than %d characters",
                        UWMP_MAX_LINE);
        if (ntok == 0)
            continue;
        if (ntok > MAX_TOKENS)
            return fail(ps, ps->line, tok[0], "more than %d values on one line", MAX_TOKENS - 1);
        const int rc = have_version ? read_body_line(ps, tok, ntok) : read_version(ps, tok, ntok);
        if (rc)
            return rc;
        have_version = true;
    }
    if (ferror(in))
        return fail(ps, ps->line, "file", "cannot read: %s",
                    read_errno ? strerror(read_errno) : "read error");
    if (!have_version)
        return fail(ps, 0, format_of(ps)->magic, "empty file; expected '%s %d' first",
                    format_of(ps)->magic, format_of(ps)->version);
    return 0;
}

/* ---- after the last line ---- */

static int require(parser_t *ps, key_id_t a, key_id_t b)
{
    if (ps->line_of[a] || (b != K_COUNT && ps->line_of[b]))
        return 0;
    if (b != K_COUNT)
        return fail(ps, 0, keys[a].name, "missing: give %s or %s", keys[a].name, keys[b].name);
    return fail(ps, 0, keys[a].name, "missing (%s)", keys[a].meaning);
}

static void cube_centre(const uwmp_scene_t *s, const int32_t c[3], double p[3])
{
    for (int a = 0; a < 3; a++)
        p[a] = ((double)c[a] + 0.5) * s->cube_mm;
}

/* The line and key of a validation fault's field. */
static int fail_at_field(parser_t *ps, const uwmp_fault_t *f)
{
    long line = 0;
    const char *key = f->field;
    const uwmp_problem_t *p = ps->p; /* NULL: a settings file, whose faults name settings only */
    if (p && strcmp(f->field, "box_mm") == 0 && f->index >= 0)
        line = p->line_of_box[f->index];
    else if (p && strcmp(f->field, "cube") == 0 && f->index >= 0)
        line = p->line_of_cube[f->index];
    else if (p && (strcmp(f->field, "start") == 0 || strcmp(f->field, "goal") == 0)) {
        const bool start = f->field[0] == 's';
        const key_id_t k = start ? (p->start_as_cube ? K_START_CUBE : K_START_MM)
                                 : (p->goal_as_cube ? K_GOAL_CUBE : K_GOAL_MM);
        key = keys[k].name;
        line = ps->line_of[k];
    } else if (uwmp_setting_find(f->field)) {
        line = ps->line_of_setting[uwmp_setting_find(f->field) - uwmp_settings_table];
    } else {
        const int k = find_key(f->field);
        if (k >= 0)
            line = ps->line_of[k];
    }
    return fail(ps, line, key, "%s", f->message);
}

/* ga_mode: the preset, under the ga_* keys given explicitly. */
static void apply_ga_preset(parser_t *ps)
{
    if (ps->ga_mode < 0)
        return;
    uwmp_settings_t *st = ps->settings, preset = *st;
    if (ps->ga_mode == 0)
        uwmp_ga_options_paper(&preset.ga);
    else
        uwmp_ga_options_tuned(&preset.ga);
    for (int r = 0; r < UWMP_SETTINGS_COUNT; r++) {
        const uwmp_setting_t *row = &uwmp_settings_table[r];
        if (uwmp_setting_is_ga_option(row) && !ps->line_of_setting[r])
            for (int i = 0; i < uwmp_setting_count(row); i++)
                uwmp_setting_set(st, row, i, uwmp_setting_get(&preset, row, i));
    }
}

static int finish(parser_t *ps)
{
    int rc;
    if ((rc = require(ps, K_BOUNDS, K_COUNT)) || (rc = require(ps, K_START_CUBE, K_START_MM)) ||
        (rc = require(ps, K_GOAL_CUBE, K_GOAL_MM)))
        return rc;
    uwmp_problem_t *p = ps->p;
    apply_ga_preset(ps);
    for (int k = 0; k < K_COUNT; k++) /* uwmp_problem_key_line: the keys, then the settings */
        p->line_of_key[k] = (int32_t)ps->line_of[k];
    for (int r = 0; r < UWMP_SETTINGS_COUNT; r++)
        p->line_of_key[K_COUNT + r] = (int32_t)ps->line_of_setting[r];
    uwmp_fault_t fault;
    if (uwmp_scene_validate(&p->scene, &fault) != UWMP_OK)
        return fail_at_field(ps, &fault);
    if (p->start_as_cube)
        cube_centre(&p->scene, p->start_cube, p->request.start_mm);
    if (p->goal_as_cube)
        cube_centre(&p->scene, p->goal_cube, p->request.goal_mm);
    if (uwmp_request_validate(&p->request, &p->scene, &fault) != UWMP_OK)
        return fail_at_field(ps, &fault);
    return 0;
}

int uwmp_problem_read(FILE *in, const char *name, uwmp_problem_t *problem, uwmp_parse_error_t *err)
{
    parser_t ps = {.name = name,
                   .p = problem,
                   .settings = &problem->request.settings,
                   .err = err,
                   .ga_mode = -1};
    memset(problem, 0, sizeof *problem);
    memset(err, 0, sizeof *err);
    uwmp_scene_default(&problem->scene);
    uwmp_request_default(&problem->request);
    if (read_lines(&ps, in))
        return -1;
    return finish(&ps);
}

_Static_assert(K_COUNT + UWMP_SETTINGS_COUNT <= UWMP_PROBLEM_MAX_KEYS, "uwmp_problem_t.line_of_key is "
                                                                       "too small");

long uwmp_problem_key_line(const uwmp_problem_t *p, const char *key)
{
    const int k = find_key(key);
    if (k >= 0)
        return p->line_of_key[k];
    const uwmp_setting_t *row = uwmp_setting_find(key);
    return row ? p->line_of_key[K_COUNT + (row - uwmp_settings_table)] : 0;
}

/* path opened for reading, or NULL with err saying why ("file: cannot open"). */
static FILE *open_input(const char *path, uwmp_parse_error_t *err)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        memset(err, 0, sizeof *err);
        snprintf(err->file, sizeof err->file, "%s", path);
        snprintf(err->key, sizeof err->key, "file");
        snprintf(err->message, sizeof err->message, "cannot open: %s", strerror(errno));
    }
    return f;
}

int uwmp_problem_load(const char *path, uwmp_problem_t *problem, uwmp_parse_error_t *err)
{
    if (strcmp(path, "-") == 0)
        return uwmp_problem_read(stdin, "stdin", problem, err);
    FILE *f = open_input(path, err);
    if (!f)
        return -1;
    const int rc = uwmp_problem_read(f, path, problem, err);
    fclose(f);
    return rc;
}

/* ---- writing ---- */

static void put_number(FILE *out, double v)
{
    char buf[UWMP_NUMBER_CHARS];
    fprintf(out, " %s", uwmp_format_double(v, buf));
}

static void put_numbers(FILE *out, const char *key, const double *v, int n)
{
    fputs(key, out);
    for (int i = 0; i < n; i++)
        put_number(out, v[i]);
    fputc('\n', out);
}

static void put_cube(FILE *out, const char *key, const int32_t c[3])
{
    fprintf(out, "%s %ld %ld %ld\n", key, (long)c[0], (long)c[1], (long)c[2]);
}

/* Every setting, one line each, in the table's order. */
static void put_settings(FILE *out, const uwmp_settings_t *st)
{
    for (int r = 0; r < UWMP_SETTINGS_COUNT; r++) {
        const uwmp_setting_t *row = &uwmp_settings_table[r];
        const double v = uwmp_setting_get(st, row, 0);
        switch (row->kind) {
        case UWMP_SETTING_REAL:
        case UWMP_SETTING_VEC3: {
            double vals[3];
            for (int i = 0; i < uwmp_setting_count(row); i++)
                vals[i] = uwmp_setting_get(st, row, i);
            put_numbers(out, row->key, vals, uwmp_setting_count(row));
            break;
        }
        case UWMP_SETTING_WORD: fprintf(out, "%s %s\n", row->key, row->words[(int)v]); break;
        case UWMP_SETTING_INT:
        case UWMP_SETTING_FLAG: fprintf(out, "%s %ld\n", row->key, (long)v); break;
        }
    }
}

int uwmp_problem_write(FILE *out, const uwmp_problem_t *p)
{
    const uwmp_scene_t *s = &p->scene;
    const uwmp_request_t *r = &p->request;
    const uwmp_settings_t *st = &r->settings;
    fprintf(out, "uwmp-problem %d\n", UWMP_PROBLEM_VERSION);
    put_numbers(out, "cube_mm", &s->cube_mm, 1);
    double bounds[6];
    memcpy(bounds, s->bounds_min_mm, sizeof s->bounds_min_mm);
    memcpy(bounds + 3, s->bounds_max_mm, sizeof s->bounds_max_mm);
    put_numbers(out, "bounds_mm", bounds, 6);
    put_numbers(out, "base_pose", s->base_pose, 6);
    put_numbers(out, "current_mps", s->current_mps, 3);
    put_numbers(out, "fluid_density", &s->fluid_density, 1);
    for (int32_t i = 0; i < s->num_boxes; i++) {
        double b[6];
        memcpy(b, s->boxes[i].min_mm, sizeof s->boxes[i].min_mm);
        memcpy(b + 3, s->boxes[i].max_mm, sizeof s->boxes[i].max_mm);
        put_numbers(out, "box_mm", b, 6);
    }
    for (int32_t i = 0; i < s->num_cubes; i++)
        put_cube(out, "cube", s->cubes[i]);
    if (p->start_as_cube)
        put_cube(out, "start_cube", p->start_cube);
    else
        put_numbers(out, "start_mm", r->start_mm, 3);
    if (p->goal_as_cube)
        put_cube(out, "goal_cube", p->goal_cube);
    else
        put_numbers(out, "goal_mm", r->goal_mm, 3);
    put_numbers(out, "start_rpy", r->start_rpy, 3);
    put_numbers(out, "goal_rpy", r->goal_rpy, 3);
    if (r->has_start_joints)
        put_numbers(out, "start_joints", r->start_joints, UWMP_MAX_JOINTS);
    fprintf(out, "seed %llu\n", (unsigned long long)r->seed);
    const double deadline_ms = (double)r->deadline_us / 1000.0;
    put_numbers(out, "deadline_ms", &deadline_ms, 1);
    put_settings(out, st);
    return ferror(out) ? -1 : 0;
}

/* ---- settings files (uwmpd --settings) ---- */

int uwmp_settings_read(FILE *in, const char *name, uwmp_settings_t *settings, uwmp_parse_error_t *err)
{
    /* The parser's target is the settings alone (no problem, no scene); *settings is left
     * unchanged on error. */
    uwmp_settings_t parsed;
    memset(&parsed, 0, sizeof parsed);
    uwmp_settings_default(&parsed);
    parser_t ps = {.name = name, .settings = &parsed, .err = err, .ga_mode = -1, .settings_only = true};
    memset(err, 0, sizeof *err);
    if (read_lines(&ps, in))
        return -1;
    apply_ga_preset(&ps);
    uwmp_fault_t fault;
    if (uwmp_settings_validate(&parsed, &fault) != UWMP_OK)
        return fail_at_field(&ps, &fault);
    *settings = parsed;
    return 0;
}

int uwmp_settings_load(const char *path, uwmp_settings_t *settings, uwmp_parse_error_t *err)
{
    FILE *f = open_input(path, err);
    if (!f)
        return -1;
    const int rc = uwmp_settings_read(f, path, settings, err);
    fclose(f);
    return rc;
}
