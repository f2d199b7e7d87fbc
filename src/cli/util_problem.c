#include <stdio.h>

#include "util.h"

int uwmp_cli_load_problem(const char *path, uwmp_problem_t *problem)
{
    uwmp_parse_error_t err;
    if (uwmp_problem_load(path, problem, &err) == 0)
        return 0;
    char msg[600];
    uwmp_parse_error_format(&err, msg, sizeof msg);
    fprintf(stderr, "%s\n", msg);
    return -1;
}
