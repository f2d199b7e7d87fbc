#include <math.h>
#include <stdlib.h>

#include "uwmp/text.h"

const char *uwmp_format_double(double v, char buf[UWMP_NUMBER_CHARS])
{
    if (!isfinite(v)) {
        snprintf(buf, UWMP_NUMBER_CHARS, "null");
        return buf;
    }
    /* 15 significant digits hold any decimal of up to 15 digits exactly
     * (DBL_DIG), so "10" stays "10" (not "1e+01"); 17 always read back. */
    for (int prec = 15; prec <= 17; prec++) {
        snprintf(buf, UWMP_NUMBER_CHARS, "%.*g", prec, v);
        if (strtod(buf, NULL) == v)
            break;
    }
    return buf;
}

void uwmp_json_string(FILE *out, const char *s)
{
    fputc('"', out);
    for (const unsigned char *c = (const unsigned char *)s; *c; c++) {
        if (*c == '"' || *c == '\\')
            fprintf(out, "\\%c", *c);
        else if (*c < 0x20)
            fprintf(out, "\\u%04x", *c);
        else
            fputc(*c, out);
    }
    fputc('"', out);
}
