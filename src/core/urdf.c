/* URDF export (include/uwmp/urdf.h): text into a caller's buffer, no I/O. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "uwmp/linalg.h"
#include "uwmp/urdf.h"

#define MM_TO_M 1e-3

typedef struct {
    char *buf;
    size_t size, len;
} out_t;

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static void
put(out_t *o, const char *fmt, ...)
{
    const size_t at = o->len < o->size ? o->len : o->size;
    va_list ap;
    va_start(ap, fmt);
    const int n = vsnprintf(o->size ? o->buf + at : NULL, o->size - at, fmt, ap);
    va_end(ap);
    if (n > 0)
        o->len += (size_t)n;
}

/* Shortest of %.15g / %.17g that reads back as the same double; -0 as 0. */
typedef struct {
    char s[32];
} num_t;

static num_t num(double x)
{
    num_t n;
    x += 0.0; /* -0 -> +0 */
    snprintf(n.s, sizeof n.s, "%.15g", x);
    if (strtod(n.s, NULL) != x)
        snprintf(n.s, sizeof n.s, "%.17g", x);
    return n;
}

/* The fixed part of DH row i, Tz(d) Tx(a) Rx(alpha), as a pose. */
static void dh_fixed(const uwmp_dh_t *dh, uwmp_pose_t *t)
{
    const double xyz[3] = {dh->a_mm, 0.0, dh->d_mm}, rpy[3] = {dh->alpha_rad, 0.0, 0.0};
    uwmp_pose_from_xyz_rpy(t, xyz, rpy);
}

static void put_origin(out_t *o, const uwmp_pose_t *t)
{
    double rpy[3];
    uwmp_pose_rpy(t, rpy);
    put(o, "<origin xyz=\"%s %s %s\" rpy=\"%s %s %s\"/>", num(t->t_mm[0] * MM_TO_M).s,
        num(t->t_mm[1] * MM_TO_M).s, num(t->t_mm[2] * MM_TO_M).s, num(rpy[0]).s, num(rpy[1]).s,
        num(rpy[2]).s);
}

static void link_name(const uwmp_arm_t *arm, int link, char name[16])
{
    if (link == 0)
        snprintf(name, 16, "base_link");
    else if (link > arm->num_joints)
        snprintf(name, 16, "tip");
    else
        snprintf(name, 16, "link%d", link);
}

/* The URDF link a DH frame's origin is rigid in: frame f (1..n) sits at
 * the end of link f's fixed part; frame 0 is base_link; the tool frame is on
 * link n. */
static int link_of_point(const uwmp_arm_t *arm, int frame)
{
    return frame > arm->num_joints ? arm->num_joints : frame;
}

/* The collision cylinders of one URDF link: the link vectors that end on it,
 * endpoints taken at the zero pose in the link's own frame (the link vector
 * is rigid in that link when the joints between its ends turn about axes
 * through its end points, as the PA-10's do; test_urdf checks it). */
static void put_collisions(out_t *o, const uwmp_arm_t *arm, int link, const uwmp_fk_t *zero)
{
    /* URDF link L (L >= 1) is DH frame L-1 turned by theta_L: at q = 0 it is
     * DH frame L-1 itself. */
    const uwmp_pose_t *lf = &zero->frame[link == 0 ? 0 : link - 1];
    uwmp_pose_t inv;
    uwmp_pose_inverse(lf, &inv);
    for (int m = 0; m < UWMP_ARM_LINKS; m++) {
        if (link_of_point(arm, arm->point_frame[m + 1]) != link)
            continue;
        double a[3], b[3], d[3];
        uwmp_pose_apply(&inv, zero->point_mm[m], a);
        uwmp_pose_apply(&inv, zero->point_mm[m + 1], b);
        for (int i = 0; i < 3; i++)
            d[i] = b[i] - a[i];
        const double len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (!(len > 0.0))
            continue; /* a zero-length link vector has no cylinder */
        /* A URDF cylinder lies along its local z, centred at its origin:
         * R = Rz(yaw) Ry(pitch) takes z to d. */
        const double pitch = atan2(sqrt(d[0] * d[0] + d[1] * d[1]), d[2]);
        const double yaw = (d[0] == 0.0 && d[1] == 0.0) ? 0.0 : atan2(d[1], d[0]);
        put(o,
            "    <collision name=\"link_vector_%d\">\n"
            "      <origin xyz=\"%s %s %s\" rpy=\"0 %s %s\"/>\n"
            "      <geometry><cylinder radius=\"%s\" length=\"%s\"/></geometry>\n"
            "    </collision>\n",
            m + 1, num(0.5 * (a[0] + b[0]) * MM_TO_M).s, num(0.5 * (a[1] + b[1]) * MM_TO_M).s,
            num(0.5 * (a[2] + b[2]) * MM_TO_M).s, num(pitch).s, num(yaw).s,
            num(arm->link_radius_mm[m] * MM_TO_M).s, num(len * MM_TO_M).s);
    }
}

static void put_link(out_t *o, const uwmp_arm_t *arm, int link, const uwmp_fk_t *zero)
{
    char name[16];
    link_name(arm, link, name);
    put(o, "  <link name=\"%s\">\n", name);
    if (link <= arm->num_joints)
        put_collisions(o, arm, link, zero);
    put(o, "  </link>\n");
}

size_t uwmp_urdf_write(const uwmp_arm_t *arm, char *buf, size_t size)
{
    out_t o = {buf, size, 0};
    if (size)
        buf[0] = '\0';
    const int n = arm->num_joints;
    const double zero_q[UWMP_MAX_JOINTS] = {0};
    uwmp_fk_t zero;
    uwmp_arm_fk(arm, zero_q, NULL, &zero);

    put(&o, "<?xml version=\"1.0\"?>\n"
            "<!-- The uwmp arm model (uwmp-arm urdf). Metres and radians. linkI is DH frame\n"
            "     I-1 turned by joint I; collision cylinders are the paper's link vectors. -->\n");
    put(&o, "<robot name=\"%s\">\n", arm->name[0] ? arm->name : "arm");
    put_link(&o, arm, 0, &zero);
    for (int i = 1; i <= n; i++) {
        char parent[16], child[16];
        link_name(arm, i - 1, parent);
        link_name(arm, i, child);
        uwmp_pose_t origin;
        if (i == 1)
            uwmp_pose_identity(&origin);
        else
            dh_fixed(&arm->dh[i - 2], &origin);
        put(&o,
            "  <joint name=\"joint%d\" type=\"revolute\">\n    <parent link=\"%s\"/>\n"
            "    <child link=\"%s\"/>\n    ",
            i, parent, child);
        put_origin(&o, &origin);
        put(&o,
            "\n    <axis xyz=\"0 0 1\"/>\n"
            "    <limit lower=\"%s\" upper=\"%s\" effort=\"%s\" velocity=\"%s\"/>\n"
            "  </joint>\n",
            num(arm->lower_rad[i - 1]).s, num(arm->upper_rad[i - 1]).s, num(arm->max_effort_nm[i - 1]).s,
            num(arm->max_velocity_rad_s[i - 1]).s);
        put_link(&o, arm, i, &zero);
    }
    /* The tool point: the last row's fixed part, then the tool offset. */
    uwmp_pose_t last, tip;
    dh_fixed(&arm->dh[n - 1], &last);
    uwmp_pose_mul(&last, &arm->tool, &tip);
    char parent[16];
    link_name(arm, n, parent);
    put(&o,
        "  <joint name=\"tip_joint\" type=\"fixed\">\n    <parent link=\"%s\"/>\n"
        "    <child link=\"tip\"/>\n    ",
        parent);
    put_origin(&o, &tip);
    put(&o, "\n  </joint>\n");
    put_link(&o, arm, n + 1, &zero);
    put(&o, "</robot>\n");
    return o.len;
}
