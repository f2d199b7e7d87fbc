#include "uwmp/error.h"

static const char *const error_text[UWMP_ERR_COUNT_] = {
    [UWMP_OK] = "no error",
    [UWMP_ERR_BAD_ARG] = "invalid argument",
    [UWMP_ERR_NOT_FINITE] = "value is not a finite number",
    [UWMP_ERR_RANGE] = "value out of range",
    [UWMP_ERR_CAPACITY] = "more entries than the compile-time capacity",
    [UWMP_ERR_EMPTY_BOX] = "box has min > max",
    [UWMP_ERR_OUTSIDE] = "outside the workspace bounds",
};

static const char *const status_name[UWMP_STATUS_COUNT_] = {
    [UWMP_STATUS_OK] = "ok",
    [UWMP_STATUS_BAD_REQUEST] = "bad_request",
    [UWMP_STATUS_STALE_SCENE] = "stale_scene",
    [UWMP_STATUS_START_BLOCKED] = "start_blocked",
    [UWMP_STATUS_GOAL_BLOCKED] = "goal_blocked",
    [UWMP_STATUS_UNREACHABLE] = "unreachable",
    [UWMP_STATUS_NO_PATH] = "no_path",
    [UWMP_STATUS_NO_POSTURE] = "no_posture",
    [UWMP_STATUS_DEADLINE] = "deadline",
    [UWMP_STATUS_INTERNAL] = "internal",
    [UWMP_STATUS_OVERLOADED] = "overloaded",
};

const char *uwmp_strerror(uwmp_err_t err)
{
    if ((unsigned)err >= UWMP_ERR_COUNT_ || !error_text[err])
        return "unknown error";
    return error_text[err];
}

const char *uwmp_status_name(uwmp_status_t status)
{
    if ((unsigned)status >= UWMP_STATUS_COUNT_ || !status_name[status])
        return "internal";
    return status_name[status];
}

/* ---- faults ---- */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fault.h"

uwmp_err_t uwmp_fault(uwmp_fault_t *fault, uwmp_err_t err, const char *field, long index,
                      const char *fmt, ...)
{
    if (!fault)
        return err;
    fault->err = err;
    fault->index = index;
    snprintf(fault->field, sizeof fault->field, "%s", field ? field : "");
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(fault->message, sizeof fault->message, fmt, ap);
    va_end(ap);
    return err;
}

uwmp_err_t uwmp_check_finite(uwmp_fault_t *fault, const char *field, long index, const double *v, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return uwmp_fault(fault, UWMP_ERR_NOT_FINITE, field, index,
                              "value %d of %d is %s, expected a finite number", i + 1, n,
                              isnan(v[i]) ? "NaN" : "infinite");
    return UWMP_OK;
}

/* The first of %.15g, %.16g, %.17g that reads back as exactly x: "0.1",
 * not "0.10000000000000001", in messages a person reads. */
typedef struct {
    char s[32];
} number_text_t;

static number_text_t number_text(double x)
{
    number_text_t n;
    for (int prec = 15; prec <= 17; prec++) {
        snprintf(n.s, sizeof n.s, "%.*g", prec, x);
        if (strtod(n.s, NULL) == x)
            break;
    }
    return n;
}

uwmp_err_t uwmp_check_range(uwmp_fault_t *fault, const char *field, long index, double v, double lo,
                            double hi)
{
    if (!isfinite(v))
        return uwmp_fault(fault, UWMP_ERR_NOT_FINITE, field, index,
                          "value is %s, expected a finite number", isnan(v) ? "NaN" : "infinite");
    if (v < lo || v > hi)
        return uwmp_fault(fault, UWMP_ERR_RANGE, field, index, "value %s is outside [%s, %s]",
                          number_text(v).s, number_text(lo).s, number_text(hi).s);
    return UWMP_OK;
}
