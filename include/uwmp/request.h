/* A plan request and the planner settings (plan_request_t in
 * ../shared/docs/protocol.md, and the request keys of a problem file). */
#ifndef UWMP_REQUEST_H
#define UWMP_REQUEST_H

#include <stdbool.h>
#include <stdint.h>

#include "uwmp/config.h"
#include "uwmp/error.h"
#include "uwmp/scene.h"

/* Defaults, next to the validation that checks them (request.c). */
#define UWMP_DEFAULT_POPULATION 60  /* Table I */
#define UWMP_DEFAULT_GENERATIONS 60 /* Table I */
#define UWMP_DEFAULT_CROSSOVER_P 0.8
#define UWMP_DEFAULT_MUTATION_P 0.02
#define UWMP_DEFAULT_ALPHA 1.0             /* each of alpha1..3, eq. (1) */
#define UWMP_DEFAULT_FITNESS_STOP 0.0      /* 0: run every generation */
#define UWMP_DEFAULT_THETA3_SAMPLES 36     /* N of §4 */
#define UWMP_DEFAULT_K 1.0                 /* each of k1..3, eq. (3) */
#define UWMP_DEFAULT_CLEARANCE_MIN_MM 50.0 /* > the tool link's 40 mm radius */
#define UWMP_DEFAULT_LINK_CLEARANCE_MIN_MM \
    10.0                                 /* every link surface keeps this from every obstacle cube */
#define UWMP_MAX_LINK_CLEARANCE_MM 100.0 /* up to the g2 influence radius R (posture.h) */
#define UWMP_DEFAULT_MAX_JOINT_STEP_RAD 0.5
#define UWMP_DEFAULT_DEADLINE_US 50000 /* 50 ms */
#define UWMP_MAX_DEADLINE_US 60000000  /* 60 s */
#define UWMP_DEFAULT_SEED 1
#define UWMP_DEFAULT_MAX_BACKTRACKS 256 /* re-choices in earlier planes before NO_PATH */
#define UWMP_MAX_BACKTRACKS_LIMIT 100000

/* The axis the planes are stacked along (paper: Y, planes X-Z). */
typedef enum {
    UWMP_SWEEP_X = 0,
    UWMP_SWEEP_Y = 1,
    UWMP_SWEEP_Z = 2,
    UWMP_SWEEP_AUTO = 3 /* the axis with the largest start-to-goal span */
} uwmp_sweep_t;

/* The drag term g3 of eq. (3) (drag.h). */
typedef enum {
    UWMP_DRAG_PAPER = 0,   /* g3 = sum A_j, A_j = a_j sin(phi_j), eq. (8)-(9), m^2 */
    UWMP_DRAG_MORISON = 1, /* cross-flow drag of each link, eq. (6)-(7) in full, N */
    UWMP_DRAG_MOMENT =
        2 /* |moment| of that drag about the arm's base: what the vehicle must hold, N m (issue 16) */
} uwmp_drag_model_t;

#define UWMP_DEFAULT_TIP_SPEED_MPS 0.05 /* the tip's constant speed along the path */
#define UWMP_DEFAULT_K_LIMIT 1.0        /* joint-limit term of E (posture.h) */
#define UWMP_DEFAULT_POSTURE_BEAM \
    1 /* kept for old problem files: only 1 (the beam search was removed) */
#define UWMP_MAX_POSTURE_BEAM 1
/* The GA options' defaults: the tuned preset (uwmp_ga_options_tuned). */
#define UWMP_DEFAULT_GA_ELITISM 1
#define UWMP_DEFAULT_GA_SEED_NEAR 0.25
#define UWMP_DEFAULT_GA_REFINE 1
#define UWMP_DEFAULT_GA_STALL 5
#define UWMP_DEFAULT_GA_RESCUE 1
#define UWMP_DEFAULT_MAX_FALLBACKS \
    1024 /* next-best cubes taken for want of a posture (chain: in all; greedy: per start posture) */

/* f1 of eq. (1): the straight-line distance to the goal (the paper), or an
 * obstacle-aware (geodesic) one on a coarse grid (guide.h), always or only
 * when the straight-line planner finds no path. */
typedef enum { UWMP_GUIDE_OFF = 0, UWMP_GUIDE_ON = 1, UWMP_GUIDE_AUTO = 2 } uwmp_guide_mode_t;

/* How the postures along the path are chosen (planner.h). */
typedef enum {
    UWMP_SEARCH_GREEDY = 0, /* point by point, the posture of least E (the paper) */
    UWMP_SEARCH_CHAIN = 1,  /* the complete chain search, greedy first (chain.h); "dp" in old files */
    UWMP_SEARCH_AUTO = 2    /* the default: the chain search */
} uwmp_posture_search_t;

/* How each plane's cube is chosen. */
typedef enum {
    UWMP_PATH_GA = 0,   /* the paper's GA (§3) */
    UWMP_PATH_EXACT = 1 /* exhaustive minimum of the same F over the plane */
} uwmp_path_mode_t;

/* Improvements beyond the paper, each a named option (ga.h explains them).
 * uwmp_ga_options_paper() turns them all off: the paper-faithful GA. */
typedef struct {
    bool elitism;              /* the best individual survives each generation */
    double seed_near_fraction; /* share of the first population placed near the previous cube, [0, 1] */
    bool refine;               /* hill-climb the best cube over its 8 in-plane neighbours at the end */
    int32_t
        stall_generations; /* stop a plane after this many generations without a better best; 0 = off */
    bool rescue_scan;      /* scan the plane exhaustively when the GA found no feasible cube */
} uwmp_ga_options_t;

typedef struct {
    int32_t population;      /* GA individuals per plane, P */
    int32_t generations;     /* GA generation cap per plane */
    double crossover_p;      /* two-point crossover probability, [0, 1] */
    double mutation_p;       /* per-bit flip probability, [0, 1] */
    double alpha[3];         /* weights of f1, f2, f3 in eq. (1), >= 0 */
    double fitness_stop;     /* stop a plane when mean F < this (mm), >= 0 */
    int32_t theta3_samples;  /* N values of the redundant joint theta3 */
    double k[3];             /* weights of g1, g2, g3 in eq. (3), >= 0 */
    double clearance_min_mm; /* the tip path (cube centres, segments) keeps at least this, mm */
    double
        link_clearance_min_mm; /* every link surface, at every waypoint and along every motion, keeps at least this, mm */
    double max_joint_step_rad; /* largest joint change between waypoints */
    uwmp_sweep_t sweep_axis;   /* default Y, as in the paper */
    uwmp_path_mode_t path_mode;
    uwmp_ga_options_t ga;    /* default: every improvement on (uwmp_ga_options_tuned) */
    int32_t max_backtracks;  /* path dead ends re-chosen before NO_PATH */
    uwmp_guide_mode_t guide; /* default auto */
    uwmp_drag_model_t drag_model;
    double tip_speed_mps;  /* tip speed along the path (drag, segment times), > 0 */
    double evaluation_max; /* a posture needs E below this; 0 = no threshold (§4 end) */
    int32_t max_fallbacks; /* cubes rejected for want of a posture before NO_POSTURE */
    double k_limit;        /* weight of the joint-limit term beyond eq. (3); 0 = the paper's E */
    int32_t posture_beam;  /* must be 1: the beam search measured no gain and was removed */
    uwmp_posture_search_t posture_search;
} uwmp_settings_t;

/* ---- the one table of settings ------------------------------------------
 * Every member of uwmp_settings_t is one row here, and the row generates
 * its default (uwmp_settings_default), its validation (the range, with the
 * key in the fault), its problem-file and settings-file key (problem_io.c:
 * reading and --write), and its LCM mapping (src/lcm/bridge.c). Adding a
 * setting: a member above, a row below (and a field in plan_request_t.lcm
 * when the wire should carry it).
 *
 * X(key, member, kind, default, lo, hi, lo_open, capacity, words, wire, meaning)
 *   key      the problem-file key, the field named in faults
 *   member   in uwmp_settings_t (may be nested: ga.elitism)
 *   kind     INT (int32_t), REAL (double), VEC3 (double[3], each value),
 *            FLAG (bool, written 0/1), WORD (an enum, one of words[])
 *   lo, hi   the valid range (for WORD: the enum values); lo_open: lo itself is not valid
 *   capacity the UWMP_MAX_* named in the fault when hi is a capacity, or NULL
 *   words    WORD: the words in enum order (request.c), else NULL
 *   wire     NOWIRE; WIRE: the same-named plan_request_t field, 0 = the
 *            default (VEC3: all three 0); WIRE_NEG0: as WIRE, and a
 *            negative value asks for exactly 0
 *   meaning  for "expected ..." in errors */
#define UWMP_PI_ 3.14159265358979323846
#define UWMP_SETTINGS(X)                                                                                \
    X(population, population, INT, UWMP_DEFAULT_POPULATION, 2, UWMP_MAX_POPULATION, 0,                  \
      "(UWMP_MAX_POPULATION)", NULL, WIRE, "an integer")                                                \
    X(generations, generations, INT, UWMP_DEFAULT_GENERATIONS, 1, UWMP_MAX_GENERATIONS, 0,              \
      "(UWMP_MAX_GENERATIONS)", NULL, WIRE, "an integer")                                               \
    X(crossover_p, crossover_p, REAL, UWMP_DEFAULT_CROSSOVER_P, 0, 1, 0, NULL, NULL, WIRE,              \
      "a probability")                                                                                  \
    X(mutation_p, mutation_p, REAL, UWMP_DEFAULT_MUTATION_P, 0, 1, 0, NULL, NULL, WIRE,                 \
      "a probability")                                                                                  \
    X(alpha, alpha, VEC3, UWMP_DEFAULT_ALPHA, 0, 1e9, 0, NULL, NULL, WIRE,                              \
      "the weights alpha1 alpha2 alpha3")                                                               \
    X(fitness_stop, fitness_stop, REAL, UWMP_DEFAULT_FITNESS_STOP, 0, 1e9, 0, NULL, NULL, WIRE,         \
      "a cost in mm")                                                                                   \
    X(theta3_samples, theta3_samples, INT, UWMP_DEFAULT_THETA3_SAMPLES, 1, UWMP_MAX_THETA3_SAMPLES, 0,  \
      "(UWMP_MAX_THETA3_SAMPLES)", NULL, WIRE, "an integer")                                            \
    X(k, k, VEC3, UWMP_DEFAULT_K, 0, 1e9, 0, NULL, NULL, WIRE, "the weights k1 k2 k3")                  \
    X(clearance_min_mm, clearance_min_mm, REAL, UWMP_DEFAULT_CLEARANCE_MIN_MM, 0, 1e4, 0, NULL, NULL,   \
      WIRE, "mm")                                                                                       \
    X(link_clearance_min_mm, link_clearance_min_mm, REAL, UWMP_DEFAULT_LINK_CLEARANCE_MIN_MM, 0,        \
      UWMP_MAX_LINK_CLEARANCE_MM, 0, NULL, NULL, WIRE_NEG0, "mm")                                       \
    X(max_joint_step_rad, max_joint_step_rad, REAL, UWMP_DEFAULT_MAX_JOINT_STEP_RAD, 0, 2.0 * UWMP_PI_, \
      1, NULL, NULL, WIRE, "rad")                                                                       \
    X(sweep_axis, sweep_axis, WORD, UWMP_SWEEP_Y, 0, UWMP_SWEEP_AUTO, 0, NULL, uwmp_sweep_words,        \
      NOWIRE, "x, y, z or auto")                                                                        \
    X(path_mode, path_mode, WORD, UWMP_PATH_GA, 0, UWMP_PATH_EXACT, 0, NULL, uwmp_path_mode_words,      \
      NOWIRE, "ga or exact")                                                                            \
    X(ga_elitism, ga.elitism, FLAG, UWMP_DEFAULT_GA_ELITISM, 0, 1, 0, NULL, NULL, NOWIRE, "0 or 1")     \
    X(ga_seed_near, ga.seed_near_fraction, REAL, UWMP_DEFAULT_GA_SEED_NEAR, 0, 1, 0, NULL, NULL,        \
      NOWIRE, "a fraction of the population")                                                           \
    X(ga_refine, ga.refine, FLAG, UWMP_DEFAULT_GA_REFINE, 0, 1, 0, NULL, NULL, NOWIRE, "0 or 1")        \
    X(ga_stall, ga.stall_generations, INT, UWMP_DEFAULT_GA_STALL, 0, UWMP_MAX_GENERATIONS, 0,           \
      "(UWMP_MAX_GENERATIONS)", NULL, NOWIRE, "generations, 0 = off")                                   \
    X(ga_rescue, ga.rescue_scan, FLAG, UWMP_DEFAULT_GA_RESCUE, 0, 1, 0, NULL, NULL, NOWIRE, "0 or 1")   \
    X(max_backtracks, max_backtracks, INT, UWMP_DEFAULT_MAX_BACKTRACKS, 0, UWMP_MAX_BACKTRACKS_LIMIT,   \
      0, NULL, NULL, NOWIRE, "an integer")                                                              \
    X(drag_model, drag_model, WORD, UWMP_DRAG_PAPER, 0, UWMP_DRAG_MOMENT, 0, NULL, uwmp_drag_words,     \
      NOWIRE, "paper, morison or moment")                                                               \
    X(tip_speed_mps, tip_speed_mps, REAL, UWMP_DEFAULT_TIP_SPEED_MPS, 1e-4, 10, 0, NULL, NULL, NOWIRE,  \
      "m/s")                                                                                            \
    X(evaluation_max, evaluation_max, REAL, 0.0, 0, 1e9, 0, NULL, NULL, NOWIRE,                         \
      "the largest E accepted, 0 = any")                                                                \
    X(max_fallbacks, max_fallbacks, INT, UWMP_DEFAULT_MAX_FALLBACKS, 0, UWMP_MAX_BACKTRACKS_LIMIT, 0,   \
      NULL, NULL, NOWIRE, "an integer")                                                                 \
    X(k_limit, k_limit, REAL, UWMP_DEFAULT_K_LIMIT, 0, 1e9, 0, NULL, NULL, NOWIRE,                      \
      "the weight of the joint-limit term")                                                             \
    X(guide, guide, WORD, UWMP_GUIDE_AUTO, 0, UWMP_GUIDE_AUTO, 0, NULL, uwmp_guide_words, NOWIRE,       \
      "off, on or auto")                                                                                \
    X(posture_beam, posture_beam, INT, UWMP_DEFAULT_POSTURE_BEAM, 1, UWMP_MAX_POSTURE_BEAM, 0,          \
      "(UWMP_MAX_POSTURE_BEAM)", NULL, NOWIRE, "1 (the beam search was removed)")                       \
    X(posture_search, posture_search, WORD, UWMP_SEARCH_AUTO, 0, UWMP_SEARCH_AUTO, 0, NULL,             \
      uwmp_search_words, NOWIRE, "greedy, chain or auto (dp = chain)")

typedef enum {
    UWMP_SETTING_INT,
    UWMP_SETTING_REAL,
    UWMP_SETTING_VEC3,
    UWMP_SETTING_FLAG,
    UWMP_SETTING_WORD
} uwmp_setting_kind_t;
typedef enum { UWMP_WIRE_NOWIRE, UWMP_WIRE_WIRE, UWMP_WIRE_WIRE_NEG0 } uwmp_setting_wire_t;

/* UWMP_SETTING_ID_population, ...: the rows' indices. */
#define UWMP_SETTING_ID_(key, ...) UWMP_SETTING_ID_##key,
typedef enum { UWMP_SETTINGS(UWMP_SETTING_ID_) UWMP_SETTINGS_COUNT } uwmp_setting_id_t;

typedef struct { /* pointers and doubles first: no padding between them */
    const char *key;
    double def, lo, hi;
    const char *capacity;
    const char *const *words; /* WORD: NULL-terminated, in enum order */
    const char *meaning;
    uwmp_setting_kind_t kind;
    unsigned offset; /* of the member in uwmp_settings_t */
    uwmp_setting_wire_t wire;
    bool lo_open;
} uwmp_setting_t;

extern const uwmp_setting_t uwmp_settings_table[UWMP_SETTINGS_COUNT];

/* The row of a key, or NULL. Old words read as new ones ("dp" = "chain"):
 * uwmp_setting_word returns the enum value of a word, or -1. */
const uwmp_setting_t *uwmp_setting_find(const char *key);
int uwmp_setting_word(const uwmp_setting_t *row, const char *word);
/* Values per row: 3 for VEC3, else 1. */
int uwmp_setting_count(const uwmp_setting_t *row);
/* Value i of a row as a double (int32, bool and enum values are exact), and back. */
double uwmp_setting_get(const uwmp_settings_t *s, const uwmp_setting_t *row, int i);
void uwmp_setting_set(uwmp_settings_t *s, const uwmp_setting_t *row, int i, double v);
/* One row's validation (the range; the key is the fault's field). */
uwmp_err_t uwmp_setting_validate(const uwmp_settings_t *s, const uwmp_setting_t *row,
                                 uwmp_fault_t *fault);
/* Is the row one of the GA options (the members the ga_mode preset sets)? */
bool uwmp_setting_is_ga_option(const uwmp_setting_t *row);

/* The two presets of the GA options. */
void uwmp_ga_options_paper(uwmp_ga_options_t *ga);
void uwmp_ga_options_tuned(uwmp_ga_options_t *ga);

typedef struct {
    double start_mm[3]; /* tool tip at the start, W, mm */
    double goal_mm[3];
    double start_rpy[3]; /* tool posture, roll pitch yaw rad (URDF) */
    double goal_rpy[3];
    bool has_start_joints;
    double start_joints[UWMP_MAX_JOINTS]; /* rad, when has_start_joints */
    uint64_t seed;                        /* same seed + scene + request => same bytes */
    int64_t deadline_us;                  /* wall-time budget of one plan, > 0 */
    uwmp_settings_t settings;
} uwmp_request_t;

/* Every field of the settings at its documented default. */
void uwmp_settings_default(uwmp_settings_t *settings);

/* A request with default settings, start/goal at the origin, the tool
 * pointing straight down (rpy 0 pi 0), seed 1 and the default deadline. */
void uwmp_request_default(uwmp_request_t *request);

/* The one validation of settings and of a request against its scene. */
uwmp_err_t uwmp_settings_validate(const uwmp_settings_t *settings, uwmp_fault_t *fault);
uwmp_err_t uwmp_request_validate(const uwmp_request_t *request, const uwmp_scene_t *scene,
                                 uwmp_fault_t *fault);
/* The same within the box [lo_mm, hi_mm] (the scene's bounds_mm; +-INFINITY
 * for the checks that do not depend on a scene). */
uwmp_err_t uwmp_request_validate_in(const uwmp_request_t *request, const double lo_mm[3],
                                    const double hi_mm[3], uwmp_fault_t *fault);

#endif /* UWMP_REQUEST_H */
