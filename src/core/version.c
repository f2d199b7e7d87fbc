#include "uwmp/version.h"

const char *uwmp_version(void)
{
    return UWMP_VERSION;
}
