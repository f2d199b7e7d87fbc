/* uwmp-arm: the arm model from the command line (URDF, FK, IK).
 *
 *   uwmp-arm urdf                  the URDF of the model on stdout
 *   uwmp-arm fk  < lines of 7 joint angles (rad)
 *   uwmp-arm ik  < lines of x y z roll pitch yaw theta3 (mm, rad)
 *
 * One JSON object per input line on stdout; a bad line gets a message on
 * stderr naming its line number and the rest still run. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "uwmp/uwmp.h"

#define PROG "uwmp-arm"

static char urdf_buf[1 << 16];

static void usage(FILE *out)
{
    fputs("usage: uwmp-arm [--base-pose \"x y z roll pitch yaw\"] COMMAND\n"
          "\n"
          "The arm model the planner uses: the Mitsubishi PA-10 7C (docs/arm.md).\n"
          "\n"
          "commands:\n"
          "  urdf   print the model as URDF (metres, radians)\n"
          "  fk     read lines of 7 joint angles (rad) on stdin; print for each\n"
          "         {\"line\": N, \"frame\": \"B\", \"link_points_mm\": [[x,y,z] x5],\n"
          "          \"tip_mm\": [x,y,z], \"rpy\": [roll,pitch,yaw]}\n"
          "         (link points: base, shoulder, elbow, wrist, tip)\n"
          "  ik     read lines of \"x y z roll pitch yaw theta3\" (mm, rad): the tool\n"
          "         pose and the value of the redundant joint 3; print for each\n"
          "         {\"line\": N, \"solutions\": [{\"joints_rad\": [7], \"branch\": B}, ...],\n"
          "          \"flags\": [...]}\n"
          "         every solution within the joint limits; branch = shoulder (1) |\n"
          "         elbow (2) | wrist (4) bits; flags name singularities met\n"
          "\n"
          "Frames: poses and points are in the arm's base frame B unless --base-pose\n"
          "places B in the workspace frame W (as a problem file's base_pose does);\n"
          "then fk prints and ik reads W. rpy is URDF's: R = Rz(yaw) Ry(pitch) Rx(roll).\n"
          "Blank lines and lines starting with '#' are skipped. Joint angles outside\n"
          "the limits make an fk line bad.\n"
          "\n"
          "  --base-pose P  B in W: x y z mm, roll pitch yaw rad (one argument)\n"
          "  -h, --help     this text\n"
          "  --version      the version of uwmp\n"
          "\n"
          "Exit status: 0 when every line was good, 2 when any line was bad or the\n"
          "command line was wrong.\n",
          out);
}

/* Parse exactly n finite numbers from s. Returns 0 or -1 with msg set. */
static int parse_numbers(const char *s, double *v, int n, char *msg, size_t msg_size)
{
    int got = 0;
    const char *p = s;
    for (;;) {
        while (*p == ' ' || *p == '\t' || *p == ',' || *p == '\r' || *p == '\n')
            p++;
        if (!*p)
            break;
        char *end;
        errno = 0;
        const double x = strtod(p, &end);
        if (end == p) {
            const int len = (int)strcspn(p, " \t,\r\n");
            snprintf(msg, msg_size, "value %d: \"%.*s\" is not a number", got + 1, len > 20 ? 20 : len,
                     p);
            return -1;
        }
        if (!isfinite(x) || errno == ERANGE) {
            snprintf(msg, msg_size, "value %d is not a finite number", got + 1);
            return -1;
        }
        if (got < n)
            v[got] = x;
        got++;
        p = end;
    }
    if (got != n) {
        snprintf(msg, msg_size, "expected %d numbers, got %d", n, got);
        return -1;
    }
    return 0;
}

static void put_vec(const double *v, int n)
{
    putchar('[');
    for (int i = 0; i < n; i++)
        printf(i ? ", %.15g" : "%.15g", v[i] == 0.0 ? 0.0 : v[i]); /* no "-0" */
    putchar(']');
}

static int do_fk(const uwmp_arm_t *arm, const uwmp_pose_t *base, const double q[], long line, char *msg,
                 size_t msg_size)
{
    const int bad = uwmp_arm_first_outside_limits(arm, q);
    if (bad >= 0) {
        snprintf(msg, msg_size, "joint %d = %.17g rad is outside [%.17g, %.17g]", bad + 1, q[bad],
                 arm->lower_rad[bad], arm->upper_rad[bad]);
        return -1;
    }
    uwmp_fk_t fk;
    uwmp_arm_fk(arm, q, base, &fk);
    double rpy[3];
    uwmp_pose_rpy(&fk.frame[fk.num_frames - 1], rpy);
    printf("{\"line\": %ld, \"frame\": \"%s\", \"link_points_mm\": [", line, base ? "W" : "B");
    for (int k = 0; k < UWMP_ARM_POINTS; k++) {
        if (k)
            fputs(", ", stdout);
        put_vec(fk.point_mm[k], 3);
    }
    fputs("], \"tip_mm\": ", stdout);
    put_vec(fk.frame[fk.num_frames - 1].t_mm, 3);
    fputs(", \"rpy\": ", stdout);
    put_vec(rpy, 3);
    fputs("}\n", stdout);
    return 0;
}

static const struct {
    uint32_t bit;
    const char *name;
} flag_names[] = {
    {UWMP_IK_OUT_OF_REACH, "out_of_reach"},
    {UWMP_IK_THETA3_UNREACHABLE, "theta3_unreachable"},
    {UWMP_IK_SINGULAR_WRIST, "singular_wrist"},
    {UWMP_IK_SINGULAR_ELBOW, "singular_elbow"},
    {UWMP_IK_SINGULAR_SHOULDER, "singular_shoulder"},
    {UWMP_IK_SINGULAR_AXIS, "singular_axis"},
    {UWMP_IK_TRUNCATED, "truncated"},
};

static int do_ik(const uwmp_arm_t *arm, const uwmp_pose_t *base, const double v[7], long line, char *msg,
                 size_t msg_size)
{
    uwmp_pose_t pose, tool_in_b;
    uwmp_pose_from_xyz_rpy(&pose, v, v + 3);
    if (base) {
        uwmp_pose_t inv;
        uwmp_pose_inverse(base, &inv);
        uwmp_pose_mul(&inv, &pose, &tool_in_b);
    } else {
        tool_in_b = pose;
    }
    uwmp_ik_result_t r;
    const uwmp_err_t e = uwmp_ik_solve(arm, &tool_in_b, v[6], NULL, &r);
    if (e == UWMP_ERR_RANGE) {
        snprintf(msg, msg_size, "theta3 = %.17g rad is outside [%.17g, %.17g]", v[6], arm->lower_rad[2],
                 arm->upper_rad[2]);
        return -1;
    }
    if (e != UWMP_OK) {
        snprintf(msg, msg_size, "%s", uwmp_strerror(e));
        return -1;
    }
    printf("{\"line\": %ld, \"solutions\": [", line);
    for (int s = 0; s < r.count; s++) {
        fputs(s ? ", {\"joints_rad\": " : "{\"joints_rad\": ", stdout);
        put_vec(r.solution[s].joints_rad, arm->num_joints);
        printf(", \"branch\": %u}", (unsigned)r.solution[s].branch);
    }
    fputs("], \"flags\": [", stdout);
    int nf = 0;
    for (size_t i = 0; i < sizeof flag_names / sizeof flag_names[0]; i++)
        if (r.flags & flag_names[i].bit)
            printf(nf++ ? ", \"%s\"" : "\"%s\"", flag_names[i].name);
    fputs("]}\n", stdout);
    return 0;
}

static int run_lines(const char *cmd, const uwmp_arm_t *arm, const uwmp_pose_t *base)
{
    const int is_fk = !strcmp(cmd, "fk");
    const int want = is_fk ? arm->num_joints : 7;
    char buf[UWMP_MAX_LINE + 2];
    long line = 0;
    int bad = 0;
    while (fgets(buf, sizeof buf, stdin)) {
        line++;
        const size_t len = strlen(buf);
        char msg[200];
        if (len == sizeof buf - 1 && buf[len - 1] != '\n') {
            int ch;
            while ((ch = getchar()) != EOF && ch != '\n')
                ;
            fprintf(stderr, PROG " %s: stdin:%ld: line longer than %d bytes\n", cmd, line,
                    UWMP_MAX_LINE);
            bad = 1;
            continue;
        }
        const char *p = buf;
        while (*p == ' ' || *p == '\t')
            p++;
        if (*p == '#' || *p == '\n' || *p == '\r' || *p == '\0')
            continue;
        double v[UWMP_MAX_JOINTS + 7]; /* room for either: the joints (fk) or pose and theta3 (ik) */
        if (parse_numbers(p, v, want, msg, sizeof msg) != 0 ||
            (is_fk ? do_fk(arm, base, v, line, msg, sizeof msg)
                   : do_ik(arm, base, v, line, msg, sizeof msg)) != 0) {
            fprintf(stderr, PROG " %s: stdin:%ld: %s\n", cmd, line, msg);
            bad = 1;
        }
        fflush(stdout);
    }
    return bad ? 2 : 0;
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {{"base-pose", required_argument, NULL, 'b'},
                                         {"help", no_argument, NULL, 'h'},
                                         {"version", no_argument, NULL, 'V'},
                                         {NULL, 0, NULL, 0}};
    uwmp_pose_t base;
    int have_base = 0;
    int c;
    while ((c = getopt_long(argc, argv, "+h", opts, NULL)) != -1) {
        switch (c) {
        case 'b': {
            double v[6];
            char msg[200];
            if (parse_numbers(optarg, v, 6, msg, sizeof msg) != 0) {
                fprintf(stderr, PROG ": --base-pose: %s\n", msg);
                return 2;
            }
            uwmp_pose_from_xyz_rpy(&base, v, v + 3);
            have_base = 1;
            break;
        }
        case 'h': usage(stdout); return 0;
        case 'V': printf("uwmp-arm %s\n", uwmp_version()); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (optind != argc - 1) {
        fprintf(stderr, PROG ": expected one command (urdf, fk, ik)\n");
        usage(stderr);
        return 2;
    }
    const char *cmd = argv[optind];
    uwmp_arm_t arm;
    uwmp_arm_default_pa10(&arm);
    uwmp_fault_t fault;
    if (uwmp_arm_validate(&arm, &fault) != UWMP_OK) {
        fprintf(stderr, PROG ": arm model: %s: %s\n", fault.field, fault.message);
        return 3;
    }
    if (!strcmp(cmd, "urdf")) {
        const size_t n = uwmp_urdf_write(&arm, urdf_buf, sizeof urdf_buf);
        if (n >= sizeof urdf_buf) {
            fprintf(stderr, PROG ": URDF longer than %zu bytes\n", sizeof urdf_buf);
            return 3;
        }
        fputs(urdf_buf, stdout);
        return 0;
    }
    if (!strcmp(cmd, "fk") || !strcmp(cmd, "ik"))
        return run_lines(cmd, &arm, have_base ? &base : NULL);
    fprintf(stderr, PROG ": unknown command '%s'\n", cmd);
    usage(stderr);
    return 2;
}
