/* Private: filling a uwmp_fault_t. */
#ifndef UWMP_FAULT_PRIV_H
#define UWMP_FAULT_PRIV_H

#include "uwmp/error.h"

/* Record err in fault (which may be NULL) and return err. The message is
 * formatted with snprintf into the fixed buffer; nothing is allocated. */
#if defined(__GNUC__)
__attribute__((format(printf, 5, 6)))
#endif
uwmp_err_t
uwmp_fault(uwmp_fault_t *fault, uwmp_err_t err, const char *field, long index, const char *fmt, ...);

/* Field checks shared by every validate function; each returns UWMP_OK or
 * records the fault. */
uwmp_err_t uwmp_check_finite(uwmp_fault_t *fault, const char *field, long index, const double *v, int n);
uwmp_err_t uwmp_check_range(uwmp_fault_t *fault, const char *field, long index, double v, double lo,
                            double hi);

#endif
