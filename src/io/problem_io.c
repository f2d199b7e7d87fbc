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
    K_CUBE_MM, K_BOUNDS, K_BASE_POSE, K_CURRENT, K_DENSITY, K_BOX, K_CUBE,
    K_START_CUBE, K_START_MM, K_GOAL_CUBE, K_GOAL_MM, K_START_RPY, K_GOAL_RPY, K_START_JOINTS,
    K_SEED, K_DEADLINE, K_POPULATION, K_GENERATIONS, K_CROSSOVER, K_MUTATION, K_ALPHA,
    K_FITNESS_STOP, K_THETA3, K_K, K_CLEARANCE, K_LINK_CLEARANCE, K_JOINT_STEP, K_SWEEP, K_PATH_MODE,
    K_GA_MODE, K_GA_ELITISM, K_GA_SEED_NEAR, K_GA_REFINE, K_GA_STALL, K_GA_RESCUE, K_MAX_BACKTRACKS,
    K_DRAG_MODEL, K_TIP_SPEED, K_EVALUATION_MAX, K_MAX_FALLBACKS, K_K_LIMIT, K_GUIDE, K_BEAM, K_SEARCH, K_COUNT
} key_id_t;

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
    [K_POPULATION] = {"population", 1, INTEGERS, false, "an integer"},
    [K_GENERATIONS] = {"generations", 1, INTEGERS, false, "an integer"},
    [K_CROSSOVER] = {"crossover_p", 1, NUMBERS, false, "a probability"},
    [K_MUTATION] = {"mutation_p", 1, NUMBERS, false, "a probability"},
    [K_ALPHA] = {"alpha", 3, NUMBERS, false, "the weights alpha1 alpha2 alpha3"},
    [K_FITNESS_STOP] = {"fitness_stop", 1, NUMBERS, false, "a cost in mm"},
    [K_THETA3] = {"theta3_samples", 1, INTEGERS, false, "an integer"},
    [K_K] = {"k", 3, NUMBERS, false, "the weights k1 k2 k3"},
    [K_CLEARANCE] = {"clearance_min_mm", 1, NUMBERS, false, "mm"},
    [K_LINK_CLEARANCE] = {"link_clearance_min_mm", 1, NUMBERS, false, "mm"},
    [K_JOINT_STEP] = {"max_joint_step_rad", 1, NUMBERS, false, "rad"},
    [K_SWEEP] = {"sweep_axis", 1, WORD, false, "x, y, z or auto"},
    [K_PATH_MODE] = {"path_mode", 1, WORD, false, "ga or exact"},
    [K_GA_MODE] = {"ga_mode", 1, WORD, false, "paper or tuned (the preset of the ga_* options)"},
    [K_GA_ELITISM] = {"ga_elitism", 1, FLAG, false, "0 or 1"},
    [K_GA_SEED_NEAR] = {"ga_seed_near", 1, NUMBERS, false, "a fraction of the population"},
    [K_GA_REFINE] = {"ga_refine", 1, FLAG, false, "0 or 1"},
    [K_GA_STALL] = {"ga_stall", 1, INTEGERS, false, "generations, 0 = off"},
    [K_GA_RESCUE] = {"ga_rescue", 1, FLAG, false, "0 or 1"},
    [K_MAX_BACKTRACKS] = {"max_backtracks", 1, INTEGERS, false, "an integer"},
    [K_DRAG_MODEL] = {"drag_model", 1, WORD, false, "paper or morison"},
    [K_TIP_SPEED] = {"tip_speed_mps", 1, NUMBERS, false, "m/s"},
    [K_EVALUATION_MAX] = {"evaluation_max", 1, NUMBERS, false, "the largest E accepted, 0 = any"},
    [K_MAX_FALLBACKS] = {"max_fallbacks", 1, INTEGERS, false, "an integer"},
    [K_K_LIMIT] = {"k_limit", 1, NUMBERS, false, "the weight of the joint-limit term"},
    [K_GUIDE] = {"guide", 1, WORD, false, "off, on or auto"},
    [K_BEAM] = {"posture_beam", 1, INTEGERS, false, "1 (the beam search was removed)"},
    [K_SEARCH] = {"posture_search", 1, WORD, false, "greedy, chain or auto (dp = chain)"},
};

/* The words of the WORD keys, in enum order. */
static const char *const sweep_words[] = {"x", "y", "z", "auto", NULL};
static const char *const path_mode_words[] = {"ga", "exact", NULL};
static const char *const ga_mode_words[] = {"paper", "tuned", NULL};
static const char *const drag_words[] = {"paper", "morison", NULL};
static const char *const guide_words[] = {"off", "on", "auto", NULL};
static const char *const search_words[] = {"greedy", "chain", "auto", "dp", NULL}; /* dp: chain, as before */

typedef struct {
    const char *name;
    long line;
    long line_of[K_COUNT]; /* where each singular key was given */
    int ga_mode;           /* -1 none, 0 paper, 1 tuned */
    uwmp_problem_t *p;
    uwmp_parse_error_t *err;
} parser_t;

#if defined(__GNUC__)
__attribute__((format(printf, 4, 5)))
#endif
static int fail(parser_t *ps, long line, const char *key, const char *fmt, ...)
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

static void set3(double dst[3], const double v[]) { memcpy(dst, v, 3 * sizeof v[0]); }

static int apply(parser_t *ps, key_id_t k, char **tok, int ntok)
{
    const key_spec_t *spec = &keys[k];
    uwmp_scene_t *s = &ps->p->scene;
    uwmp_request_t *r = &ps->p->request;
    uwmp_settings_t *st = &r->settings;
    double v[MAX_TOKENS] = {0};
    long long n[MAX_TOKENS] = {0};
    if (ntok != spec->count)
        return fail(ps, ps->line, spec->name, "expected %d number%s (%s), got %d", spec->count,
                    spec->count == 1 ? "" : "s", spec->meaning, ntok);
    int word = -1;
    if (spec->kind == WORD) {
        const char *const *words = k == K_SWEEP       ? sweep_words
                                 : k == K_PATH_MODE ? path_mode_words
                                 : k == K_GA_MODE   ? ga_mode_words
                                 : k == K_GUIDE     ? guide_words
                                 : k == K_SEARCH    ? search_words
                                                    : drag_words;
        for (int w = 0; words[w]; w++)
            if (strcmp(tok[0], words[w]) == 0)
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
    switch (k) {
    case K_CUBE_MM: s->cube_mm = v[0]; break;
    case K_BOUNDS: set3(s->bounds_min_mm, v); set3(s->bounds_max_mm, v + 3); break;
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
    case K_POPULATION: st->population = (int32_t)n[0]; break;
    case K_GENERATIONS: st->generations = (int32_t)n[0]; break;
    case K_CROSSOVER: st->crossover_p = v[0]; break;
    case K_MUTATION: st->mutation_p = v[0]; break;
    case K_ALPHA: set3(st->alpha, v); break;
    case K_FITNESS_STOP: st->fitness_stop = v[0]; break;
    case K_THETA3: st->theta3_samples = (int32_t)n[0]; break;
    case K_K: set3(st->k, v); break;
    case K_CLEARANCE: st->clearance_min_mm = v[0]; break;
    case K_LINK_CLEARANCE: st->link_clearance_min_mm = v[0]; break;
    case K_JOINT_STEP: st->max_joint_step_rad = v[0]; break;
    case K_SWEEP: st->sweep_axis = (uwmp_sweep_t)word; break;
    case K_PATH_MODE: st->path_mode = (uwmp_path_mode_t)word; break;
    case K_GA_MODE: ps->ga_mode = word; break;
    case K_GA_ELITISM: st->ga.elitism = n[0] != 0; break;
    case K_GA_SEED_NEAR: st->ga.seed_near_fraction = v[0]; break;
    case K_GA_REFINE: st->ga.refine = n[0] != 0; break;
    case K_GA_STALL: st->ga.stall_generations = (int32_t)n[0]; break;
    case K_GA_RESCUE: st->ga.rescue_scan = n[0] != 0; break;
    case K_MAX_BACKTRACKS: st->max_backtracks = (int32_t)n[0]; break;
    case K_DRAG_MODEL: st->drag_model = (uwmp_drag_model_t)word; break;
    case K_TIP_SPEED: st->tip_speed_mps = v[0]; break;
    case K_EVALUATION_MAX: st->evaluation_max = v[0]; break;
    case K_MAX_FALLBACKS: st->max_fallbacks = (int32_t)n[0]; break;
    case K_K_LIMIT: st->k_limit = v[0]; break;
    case K_GUIDE: st->guide = (uwmp_guide_mode_t)word; break;
    case K_BEAM: st->posture_beam = (int32_t)n[0]; break;
    case K_SEARCH: st->posture_search = word == 3 ? UWMP_SEARCH_CHAIN : (uwmp_posture_search_t)word; break;
    case K_COUNT: break;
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

static int read_version(parser_t *ps, char **tok, int ntok)
{
    if (strcmp(tok[0], "uwmp-problem") != 0)
        return fail(ps, ps->line, tok[0],
                    "the first line must be 'uwmp-problem %d' (the format and its version)",
                    UWMP_PROBLEM_VERSION);
    if (ntok != 2 || strcmp(tok[1], "1") != 0)
        return fail(ps, ps->line, "uwmp-problem", "unsupported version '%s', expected %d",
                    ntok > 1 ? tok[1] : "", UWMP_PROBLEM_VERSION);
    return 0;
}

static int read_body_line(parser_t *ps, char **tok, int ntok)
{
    const int k = find_key(tok[0]);
    if (k < 0)
        return fail(ps, ps->line, tok[0], "unknown key");
    if (!keys[k].repeatable) {
        if (ps->line_of[k])
            return fail(ps, ps->line, tok[0], "given twice (first on line %ld)", ps->line_of[k]);
        const key_id_t twin = k == K_START_CUBE ? K_START_MM : k == K_START_MM ? K_START_CUBE
                            : k == K_GOAL_CUBE  ? K_GOAL_MM  : k == K_GOAL_MM  ? K_GOAL_CUBE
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
            return fail(ps, ps->line, ntok > 0 ? tok[0] : "line",
                        "line longer than %d characters", UWMP_MAX_LINE);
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
        return fail(ps, 0, "uwmp-problem", "empty file; expected 'uwmp-problem %d' first",
                    UWMP_PROBLEM_VERSION);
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
    if (strcmp(f->field, "box_mm") == 0 && f->index >= 0)
        line = ps->p->line_of_box[f->index];
    else if (strcmp(f->field, "cube") == 0 && f->index >= 0)
        line = ps->p->line_of_cube[f->index];
    else if (strcmp(f->field, "start") == 0 || strcmp(f->field, "goal") == 0) {
        const bool start = f->field[0] == 's';
        const key_id_t k = start ? (ps->p->start_as_cube ? K_START_CUBE : K_START_MM)
                                 : (ps->p->goal_as_cube ? K_GOAL_CUBE : K_GOAL_MM);
        key = keys[k].name;
        line = ps->line_of[k];
    } else {
        const int k = find_key(f->field);
        if (k >= 0)
            line = ps->line_of[k];
    }
    return fail(ps, line, key, "%s", f->message);
}

static int finish(parser_t *ps)
{
    int rc;
    if ((rc = require(ps, K_BOUNDS, K_COUNT)) || (rc = require(ps, K_START_CUBE, K_START_MM)) ||
        (rc = require(ps, K_GOAL_CUBE, K_GOAL_MM)))
        return rc;
    uwmp_problem_t *p = ps->p;
    if (ps->ga_mode >= 0) { /* the preset, under the ga_* keys given explicitly */
        uwmp_ga_options_t preset, *ga = &p->request.settings.ga;
        if (ps->ga_mode == 0)
            uwmp_ga_options_paper(&preset);
        else
            uwmp_ga_options_tuned(&preset);
        if (!ps->line_of[K_GA_ELITISM])
            ga->elitism = preset.elitism;
        if (!ps->line_of[K_GA_SEED_NEAR])
            ga->seed_near_fraction = preset.seed_near_fraction;
        if (!ps->line_of[K_GA_REFINE])
            ga->refine = preset.refine;
        if (!ps->line_of[K_GA_STALL])
            ga->stall_generations = preset.stall_generations;
        if (!ps->line_of[K_GA_RESCUE])
            ga->rescue_scan = preset.rescue_scan;
    }
    for (int k = 0; k < K_COUNT; k++)
        p->line_of_key[k] = (int32_t)ps->line_of[k];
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
    parser_t ps = {.name = name, .p = problem, .err = err, .ga_mode = -1};
    memset(problem, 0, sizeof *problem);
    memset(err, 0, sizeof *err);
    uwmp_scene_default(&problem->scene);
    uwmp_request_default(&problem->request);
    if (read_lines(&ps, in))
        return -1;
    return finish(&ps);
}

_Static_assert(K_COUNT <= UWMP_PROBLEM_MAX_KEYS, "uwmp_problem_t.line_of_key is too small");

long uwmp_problem_key_line(const uwmp_problem_t *p, const char *key)
{
    const int k = find_key(key);
    return k >= 0 ? p->line_of_key[k] : 0;
}

int uwmp_problem_load(const char *path, uwmp_problem_t *problem, uwmp_parse_error_t *err)
{
    if (strcmp(path, "-") == 0)
        return uwmp_problem_read(stdin, "stdin", problem, err);
    FILE *f = fopen(path, "r");
    if (!f) {
        memset(err, 0, sizeof *err);
        snprintf(err->file, sizeof err->file, "%s", path);
        snprintf(err->key, sizeof err->key, "file");
        snprintf(err->message, sizeof err->message, "cannot open: %s", strerror(errno));
        return -1;
    }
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
    fprintf(out, "population %ld\ngenerations %ld\n", (long)st->population, (long)st->generations);
    put_numbers(out, "crossover_p", &st->crossover_p, 1);
    put_numbers(out, "mutation_p", &st->mutation_p, 1);
    put_numbers(out, "alpha", st->alpha, 3);
    put_numbers(out, "fitness_stop", &st->fitness_stop, 1);
    fprintf(out, "theta3_samples %ld\n", (long)st->theta3_samples);
    put_numbers(out, "k", st->k, 3);
    put_numbers(out, "clearance_min_mm", &st->clearance_min_mm, 1);
    put_numbers(out, "link_clearance_min_mm", &st->link_clearance_min_mm, 1);
    put_numbers(out, "max_joint_step_rad", &st->max_joint_step_rad, 1);
    fprintf(out, "sweep_axis %s\npath_mode %s\n", sweep_words[st->sweep_axis],
            path_mode_words[st->path_mode]);
    fprintf(out, "ga_elitism %d\n", st->ga.elitism ? 1 : 0);
    put_numbers(out, "ga_seed_near", &st->ga.seed_near_fraction, 1);
    fprintf(out, "ga_refine %d\nga_stall %ld\nga_rescue %d\nmax_backtracks %ld\n",
            st->ga.refine ? 1 : 0, (long)st->ga.stall_generations, st->ga.rescue_scan ? 1 : 0,
            (long)st->max_backtracks);
    fprintf(out, "drag_model %s\n", drag_words[st->drag_model]);
    put_numbers(out, "tip_speed_mps", &st->tip_speed_mps, 1);
    put_numbers(out, "evaluation_max", &st->evaluation_max, 1);
    fprintf(out, "max_fallbacks %ld\n", (long)st->max_fallbacks);
    put_numbers(out, "k_limit", &st->k_limit, 1);
    fprintf(out, "guide %s\n", guide_words[st->guide]);
    fprintf(out, "posture_beam %ld\nposture_search %s\n", (long)st->posture_beam,
            search_words[st->posture_search]);
    return ferror(out) ? -1 : 0;
}
