/* Shared by the tests: cmocka plus what Debian's cmocka 1.1.5 lacks. */
#ifndef UWMP_TEST_H
#define UWMP_TEST_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

/* cmocka >= 1.1.6 has assert_double_equal; 1.1.5 has only float. */
#ifndef assert_double_equal
#define assert_double_equal(a, b, tol)                                                           \
    do {                                                                                         \
        const double uwmp_a_ = (a), uwmp_b_ = (b), uwmp_t_ = (tol);                              \
        if (!(fabs(uwmp_a_ - uwmp_b_) <= uwmp_t_))                                               \
            fail_msg("%s = %.17g, %s = %.17g, differ by more than %g", #a, uwmp_a_, #b, uwmp_b_, \
                     uwmp_t_);                                                                   \
    } while (0)
#endif

#endif
