#include <math.h>
#include <stddef.h>

#include "fault.h"
#include "uwmp/request.h"

#define PI 3.14159265358979323846

void uwmp_ga_options_paper(uwmp_ga_options_t *ga)
{
    ga->elitism = false;
    ga->seed_near_fraction = 0.0;
    ga->refine = false;
    ga->stall_generations = 0;
    ga->rescue_scan = false;
}

void uwmp_ga_options_tuned(uwmp_ga_options_t *ga)
{
    ga->elitism = UWMP_DEFAULT_GA_ELITISM;
    ga->seed_near_fraction = UWMP_DEFAULT_GA_SEED_NEAR;
    ga->refine = UWMP_DEFAULT_GA_REFINE;
    ga->stall_generations = UWMP_DEFAULT_GA_STALL;
    ga->rescue_scan = UWMP_DEFAULT_GA_RESCUE;
}

/* ---- the table (request.h, UWMP_SETTINGS) ---- */

/* The words of the WORD settings, in enum order. */
static const char *const uwmp_sweep_words[] = {"x", "y", "z", "auto", NULL};
static const char *const uwmp_path_mode_words[] = {"ga", "exact", NULL};
static const char *const uwmp_drag_words[] = {"paper", "morison", "moment", NULL};
static const char *const uwmp_guide_words[] = {"off", "on", "auto", NULL};
static const char *const uwmp_search_words[] = {"greedy", "chain", "auto", NULL};

/* Old words still read: {row key, old word, the word it means}. */
static const char *const word_aliases[][3] = {{"posture_search", "dp", "chain"}};

_Static_assert(sizeof(uwmp_sweep_t) == sizeof(int32_t) && sizeof(uwmp_path_mode_t) == sizeof(int32_t) &&
                   sizeof(uwmp_drag_model_t) == sizeof(int32_t) &&
                   sizeof(uwmp_guide_mode_t) == sizeof(int32_t) &&
                   sizeof(uwmp_posture_search_t) == sizeof(int32_t),
               "WORD settings are stored as 32-bit enums");

#define UWMP_SETTING_ROW_(key_, member_, kind_, def_, lo_, hi_, lo_open_, capacity_, words_, wire_, \
                          meaning_)                                                                 \
    {.key = #key_,                                                                                  \
     .def = (double)(def_),                                                                         \
     .lo = (double)(lo_),                                                                           \
     .hi = (double)(hi_),                                                                           \
     .capacity = (capacity_),                                                                       \
     .words = (words_),                                                                             \
     .meaning = (meaning_),                                                                         \
     .kind = UWMP_SETTING_##kind_,                                                                  \
     .offset = (unsigned)offsetof(uwmp_settings_t, member_),                                        \
     .wire = UWMP_WIRE_##wire_,                                                                     \
     .lo_open = (lo_open_) != 0},
const uwmp_setting_t uwmp_settings_table[UWMP_SETTINGS_COUNT] = {UWMP_SETTINGS(UWMP_SETTING_ROW_)};

static int str_equal(const char *a, const char *b)
{
    while (*a && *a == *b)
        a++, b++;
    return *a == *b;
}

const uwmp_setting_t *uwmp_setting_find(const char *key)
{
    for (int i = 0; i < UWMP_SETTINGS_COUNT; i++)
        if (str_equal(uwmp_settings_table[i].key, key))
            return &uwmp_settings_table[i];
    return NULL;
}

int uwmp_setting_word(const uwmp_setting_t *row, const char *word)
{
    if (!row->words)
        return -1;
    for (size_t a = 0; a < sizeof word_aliases / sizeof word_aliases[0]; a++)
        if (str_equal(word_aliases[a][0], row->key) && str_equal(word_aliases[a][1], word))
            word = word_aliases[a][2];
    for (int w = 0; w <= (int)row->hi && row->words[w]; w++)
        if (str_equal(row->words[w], word))
            return w;
    return -1;
}

int uwmp_setting_count(const uwmp_setting_t *row)
{
    return row->kind == UWMP_SETTING_VEC3 ? 3 : 1;
}

double uwmp_setting_get(const uwmp_settings_t *s, const uwmp_setting_t *row, int i)
{
    const unsigned char *p = (const unsigned char *)s + row->offset;
    switch (row->kind) {
    case UWMP_SETTING_INT:
    case UWMP_SETTING_WORD: return (double)*(const int32_t *)(const void *)p;
    case UWMP_SETTING_FLAG: return *(const bool *)(const void *)p ? 1.0 : 0.0;
    case UWMP_SETTING_VEC3: return ((const double *)(const void *)p)[i];
    case UWMP_SETTING_REAL: break;
    }
    return *(const double *)(const void *)p;
}

void uwmp_setting_set(uwmp_settings_t *s, const uwmp_setting_t *row, int i, double v)
{
    unsigned char *p = (unsigned char *)s + row->offset;
    switch (row->kind) {
    case UWMP_SETTING_INT:
    case UWMP_SETTING_WORD: *(int32_t *)(void *)p = (int32_t)v; return;
    case UWMP_SETTING_FLAG: *(bool *)(void *)p = v != 0.0; return;
    case UWMP_SETTING_VEC3: ((double *)(void *)p)[i] = v; return;
    case UWMP_SETTING_REAL: break;
    }
    *(double *)(void *)p = v;
}

bool uwmp_setting_is_ga_option(const uwmp_setting_t *row)
{
    return row->offset >= offsetof(uwmp_settings_t, ga) &&
           row->offset < offsetof(uwmp_settings_t, ga) + sizeof(uwmp_ga_options_t);
}

void uwmp_settings_default(uwmp_settings_t *s)
{
    for (int r = 0; r < UWMP_SETTINGS_COUNT; r++)
        for (int i = 0; i < uwmp_setting_count(&uwmp_settings_table[r]); i++)
            uwmp_setting_set(s, &uwmp_settings_table[r], i, uwmp_settings_table[r].def);
}

void uwmp_request_default(uwmp_request_t *r)
{
    for (int a = 0; a < 3; a++) {
        r->start_mm[a] = r->goal_mm[a] = 0.0;
        /* Tool pointing straight down: rpy (0, pi, 0). */
        r->start_rpy[a] = r->goal_rpy[a] = (a == 1) ? PI : 0.0;
    }
    r->has_start_joints = false;
    for (int j = 0; j < UWMP_MAX_JOINTS; j++)
        r->start_joints[j] = 0.0;
    r->seed = UWMP_DEFAULT_SEED;
    r->deadline_us = UWMP_DEFAULT_DEADLINE_US;
    uwmp_settings_default(&r->settings);
}

uwmp_err_t uwmp_setting_validate(const uwmp_settings_t *s, const uwmp_setting_t *row,
                                 uwmp_fault_t *fault)
{
    const double lo = row->lo, hi = row->hi;
    for (int i = 0; i < uwmp_setting_count(row); i++) {
        const double v = uwmp_setting_get(s, row, i);
        switch (row->kind) {
        case UWMP_SETTING_INT:
            if (v < lo || v > hi)
                return uwmp_fault(fault, v > hi ? UWMP_ERR_CAPACITY : UWMP_ERR_RANGE, row->key, -1,
                                  "%ld is outside %ld..%ld%s%s", (long)v, (long)lo, (long)hi,
                                  row->capacity ? " " : "", row->capacity ? row->capacity : "");
            break;
        case UWMP_SETTING_WORD:
        case UWMP_SETTING_FLAG:
            if (v < lo || v > hi)
                return uwmp_fault(fault, UWMP_ERR_RANGE, row->key, -1, "expected %s", row->meaning);
            break;
        case UWMP_SETTING_REAL:
        case UWMP_SETTING_VEC3:
            if (row->lo_open && isfinite(v) && !(v > lo))
                return uwmp_fault(fault, UWMP_ERR_RANGE, row->key, -1,
                                  "value %.17g is outside (%.17g, %.17g]", v, lo, hi);
            {
                const uwmp_err_t e = uwmp_check_range(fault, row->key, -1, v, lo, hi);
                if (e)
                    return e;
            }
            break;
        }
    }
    return UWMP_OK;
}

uwmp_err_t uwmp_settings_validate(const uwmp_settings_t *s, uwmp_fault_t *fault)
{
    for (int r = 0; r < UWMP_SETTINGS_COUNT; r++) {
        const uwmp_err_t e = uwmp_setting_validate(s, &uwmp_settings_table[r], fault);
        if (e)
            return e;
    }
    return UWMP_OK;
}

static uwmp_err_t check_inside(uwmp_fault_t *fault, const char *field, const double p[3],
                               const double lo_mm[3], const double hi_mm[3])
{
    uwmp_err_t e = uwmp_check_finite(fault, field, -1, p, 3);
    if (e)
        return e;
    for (int a = 0; a < 3; a++)
        if (p[a] < lo_mm[a] || p[a] > hi_mm[a])
            return uwmp_fault(fault, UWMP_ERR_OUTSIDE, field, -1,
                              "(%.17g, %.17g, %.17g) mm is outside bounds_mm on %c", p[0], p[1], p[2],
                              "xyz"[a]);
    return UWMP_OK;
}

static uwmp_err_t check_angles(uwmp_fault_t *fault, const char *field, const double *v, int n)
{
    for (int i = 0; i < n; i++) {
        uwmp_err_t e = uwmp_check_range(fault, field, -1, v[i], -4.0 * PI, 4.0 * PI);
        if (e)
            return e;
    }
    return UWMP_OK;
}

uwmp_err_t uwmp_request_validate(const uwmp_request_t *r, const uwmp_scene_t *scene, uwmp_fault_t *fault)
{
    if (!r || !scene)
        return uwmp_fault(fault, UWMP_ERR_BAD_ARG, "request", -1, "no request or scene given");
    return uwmp_request_validate_in(r, scene->bounds_min_mm, scene->bounds_max_mm, fault);
}

uwmp_err_t uwmp_request_validate_in(const uwmp_request_t *r, const double lo_mm[3],
                                    const double hi_mm[3], uwmp_fault_t *fault)
{
    if (!r || !lo_mm || !hi_mm)
        return uwmp_fault(fault, UWMP_ERR_BAD_ARG, "request", -1, "no request or bounds given");
    uwmp_err_t e;
    if ((e = check_inside(fault, "start", r->start_mm, lo_mm, hi_mm)) ||
        (e = check_inside(fault, "goal", r->goal_mm, lo_mm, hi_mm)) ||
        (e = check_angles(fault, "start_rpy", r->start_rpy, 3)) ||
        (e = check_angles(fault, "goal_rpy", r->goal_rpy, 3)))
        return e;
    if (r->has_start_joints &&
        (e = check_angles(fault, "start_joints", r->start_joints, UWMP_MAX_JOINTS)))
        return e;
    if (r->deadline_us <= 0 || r->deadline_us > UWMP_MAX_DEADLINE_US)
        return uwmp_fault(fault, UWMP_ERR_RANGE, "deadline_ms", -1,
                          "%.3f ms, expected a value in (0, %d]", (double)r->deadline_us / 1000.0,
                          UWMP_MAX_DEADLINE_US / 1000);
    return uwmp_settings_validate(&r->settings, fault);
}
