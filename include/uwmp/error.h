/* Errors (misuse: bad data, bad settings) apart from outcomes (how a plan
 * ended), as OSQP keeps osqp_error_type apart from osqp_status_type. */
#ifndef UWMP_ERROR_H
#define UWMP_ERROR_H

/* What went wrong with the input; every core entry point returns one. */
typedef enum {
    UWMP_OK = 0,
    UWMP_ERR_BAD_ARG,    /* a null pointer or an out-of-range argument */
    UWMP_ERR_NOT_FINITE, /* NaN or infinity in a numeric field */
    UWMP_ERR_RANGE,      /* a value outside its documented range */
    UWMP_ERR_CAPACITY,   /* more entries than a UWMP_MAX_* capacity */
    UWMP_ERR_EMPTY_BOX,  /* a box with min > max on some axis */
    UWMP_ERR_OUTSIDE,    /* a cube or point outside the workspace bounds */
    UWMP_ERR_COUNT_
} uwmp_err_t;

/* How a plan ended. The numbers are the wire values of trajectory_t.status
 * (../shared/docs/protocol.md); keep them in step. */
typedef enum {
    UWMP_STATUS_OK = 0,
    UWMP_STATUS_BAD_REQUEST = 1,
    UWMP_STATUS_STALE_SCENE = 2,
    UWMP_STATUS_START_BLOCKED = 3,
    UWMP_STATUS_GOAL_BLOCKED = 4,
    UWMP_STATUS_UNREACHABLE = 5,
    UWMP_STATUS_NO_PATH = 6,
    UWMP_STATUS_NO_POSTURE = 7,
    UWMP_STATUS_DEADLINE = 8,
    UWMP_STATUS_INTERNAL = 9,
    UWMP_STATUS_OVERLOADED = 10, /* the daemon's request queue was full (never planned) */
    UWMP_STATUS_COUNT_
} uwmp_status_t;

/* A sentence for each error, from one table. Never NULL. */
const char *uwmp_strerror(uwmp_err_t err);

/* The lower-case name of a status as it appears in JSON ("ok", "no_path"). */
const char *uwmp_status_name(uwmp_status_t status);

/* Where an input is wrong: the field (as named in the problem file and the
 * LCM message), the entry index for repeated fields (-1 otherwise), and a
 * sentence a person can act on. Filled by every validate function. */
typedef struct {
    uwmp_err_t err;
    char field[32];
    long index;
    char message[160];
} uwmp_fault_t;

#endif /* UWMP_ERROR_H */
