/* A program outside the tree, built against an installed uwmp with
 * `pkg-config --cflags --libs --static uwmp` alone (tests/test_install.sh):
 * plans a problem file and prints the status, the waypoint count and the
 * library's version. Exit 0 when the plan is OK. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <time.h>

#include <uwmp/uwmp.h>
#include <bridge.h> /* the LCM bridge's header is installed and compiles too */

static uwmp_problem_t problem; /* large: static */
static uwmp_planner_t planner;

static int64_t monotonic_ns(void *ctx)
{
    (void)ctx;
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: plan_table1 FILE.problem\n");
        return 2;
    }
    uwmp_parse_error_t err;
    if (uwmp_problem_load(argv[1], &problem, &err) != 0) {
        char msg[600];
        uwmp_parse_error_format(&err, msg, sizeof msg);
        fprintf(stderr, "%s\n", msg);
        return 2;
    }
    uwmp_fault_t fault;
    if (uwmp_planner_init(&planner, NULL, &fault) != UWMP_OK ||
        uwmp_planner_set_scene(&planner, &problem.scene, &fault) != UWMP_OK) {
        fprintf(stderr, "%s: %s\n", fault.field, fault.message);
        return 2;
    }
    problem.request.deadline_us = 10 * 1000 * 1000; /* not a timing test: 10 s */
    const uwmp_clock_t clock = {monotonic_ns, NULL};
    const uwmp_status_t st = uwmp_planner_plan(&planner, &problem.request, &clock);
    printf("status %s waypoints %d version %s\n", uwmp_status_name(st), (int)planner.traj.num_waypoints,
           uwmp_version());
    return st == UWMP_STATUS_OK ? 0 : 3;
}
