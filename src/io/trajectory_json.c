#include "uwmp/trajectory_json.h"
#include "uwmp/text.h"

static void numbers(FILE *out, const double *v, int n)
{
    char buf[UWMP_NUMBER_CHARS];
    fputc('[', out);
    for (int i = 0; i < n; i++)
        fprintf(out, "%s%s", i ? ", " : "", uwmp_format_double(v[i], buf));
    fputc(']', out);
}

static void field(FILE *out, const char *name, double v)
{
    char buf[UWMP_NUMBER_CHARS];
    fprintf(out, ", \"%s\": %s", name, uwmp_format_double(v, buf));
}

static void waypoint(FILE *out, const uwmp_waypoint_t *w)
{
    fprintf(out, "    { \"cube\": [%ld, %ld, %ld], \"tip_mm\": ", (long)w->cube[0], (long)w->cube[1],
            (long)w->cube[2]);
    numbers(out, w->tip_mm, 3);
    fputs(", \"rpy\": ", out);
    numbers(out, w->rpy, 3);
    fputs(", \"joints_rad\": ", out);
    numbers(out, w->joints_rad, UWMP_MAX_JOINTS);
    fprintf(out, ", \"branch\": %lu,\n      \"link_points_mm\": [", (unsigned long)w->branch);
    for (int k = 0; k < UWMP_ARM_POINTS; k++) {
        fputs(k ? ", " : "", out);
        numbers(out, w->link_points_mm[k], 3);
    }
    fputc(']', out);
    field(out, "clearance_mm", w->clearance_mm);
    field(out, "drag_area_m2", w->drag_area_m2);
    field(out, "drag_n", w->drag_n);
    field(out, "evaluation", w->evaluation);
    field(out, "time_s", w->time_s);
    fputs(",\n      \"joint_velocities_rad_s\": ", out);
    numbers(out, w->joint_velocities_rad_s, UWMP_MAX_JOINTS);
    fputs(", \"base_force_n\": ", out);
    numbers(out, w->base_force_n, 3);
    fputs(", \"base_moment_nm\": ", out);
    numbers(out, w->base_moment_nm, 3);
    fputs(" }", out);
}

/* The timed motion's summary and what it was timed against (timing.h). */
static void timing(FILE *out, const uwmp_trajectory_t *t)
{
    char b[UWMP_NUMBER_CHARS];
    fprintf(out, "  \"tip_speed_mps\": %s,\n  \"max_velocity_rad_s\": ",
            uwmp_format_double(t->tip_speed_mps, b));
    numbers(out, t->max_velocity_rad_s, UWMP_MAX_JOINTS);
    fputs(",\n  \"max_acceleration_rad_s2\": ", out);
    numbers(out, t->max_acceleration_rad_s2, UWMP_MAX_JOINTS);
    fputs(",\n", out);
    const struct {
        const char *name;
        double v;
    } f[] = {{"duration_s", t->duration_s},
             {"peak_velocity_ratio", t->peak_velocity_ratio},
             {"peak_acceleration_ratio", t->peak_acceleration_ratio},
             {"peak_base_force_n", t->peak_base_force_n},
             {"mean_base_force_n", t->mean_base_force_n},
             {"peak_base_moment_nm", t->peak_base_moment_nm},
             {"mean_base_moment_nm", t->mean_base_moment_nm}};
    for (size_t i = 0; i < sizeof f / sizeof f[0]; i++)
        fprintf(out, "  \"%s\": %s,\n", f[i].name, uwmp_format_double(f[i].v, b));
}

int uwmp_trajectory_write_json(FILE *out, const uwmp_trajectory_t *t, const char *arm_name,
                               uint64_t seed)
{
    fputs("{\n  \"status\": ", out);
    uwmp_json_string(out, uwmp_status_name(t->status));
    fputs(",\n  \"message\": ", out);
    uwmp_json_string(out, t->message);
    fputs(",\n  \"arm\": ", out);
    uwmp_json_string(out, arm_name);
    fprintf(out,
            ",\n  \"seed\": %llu,\n  \"plan_us\": %lld,\n  \"path_us\": %lld,\n  \"posture_us\": "
            "%lld,\n",
            (unsigned long long)seed, (long long)t->plan_us, (long long)t->path_us,
            (long long)t->posture_us);
    fprintf(out, "  \"sweep_axis\": \"%c\",\n", "xyz"[t->axis % 3]);
    fprintf(out, "  \"fallbacks\": %ld,\n  \"generations_total\": %lld,\n", (long)t->fallbacks,
            (long long)t->generations_total);
    fprintf(out, "  \"backtracks\": %ld,\n  \"ik_calls\": %lld,\n  \"planes_cut\": %ld,\n",
            (long)t->backtracks, (long long)t->ik_calls, (long)t->planes_cut);
    timing(out, t);
    fputs("  \"waypoints\": [", out);
    for (int32_t i = 0; i < t->num_waypoints; i++) {
        fputs(i ? ",\n" : "\n", out);
        waypoint(out, &t->waypoint[i]);
    }
    fputs(t->num_waypoints ? "\n  ]\n}\n" : "]\n}\n", out);
    return ferror(out) ? -1 : 0;
}
