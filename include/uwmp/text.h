/* Text output shared by the writers (problem file, JSON). */
#ifndef UWMP_TEXT_H
#define UWMP_TEXT_H

#include <stdio.h>

#define UWMP_NUMBER_CHARS 32

/* The first of %.15g, %.16g, %.17g that reads back as exactly v (a bit-exact
 * round trip, and the shortest form for any value that has a decimal of up
 * to 15 digits: 10, 0.1, -1000, 1200), into buf[UWMP_NUMBER_CHARS]; returns
 * buf. Non-finite values give "null". */
const char *uwmp_format_double(double v, char buf[UWMP_NUMBER_CHARS]);

/* s as a JSON string literal, quotes included. */
void uwmp_json_string(FILE *out, const char *s);

#endif
