/* The arm model as data, and its forward kinematics (paper §4, Fig. 7-8).
 *
 * Frames. B is the arm's base frame: origin on the axis of joint 1 at the
 * mounting face, z up along that axis at the zero pose. W is the workspace
 * frame of the scene; the scene's base_pose (x y z mm, roll pitch yaw rad,
 * URDF R = Rz(yaw) Ry(pitch) Rx(roll)) places B in W. DH frame i (i = 1..n)
 * is the frame after joint i in standard Denavit-Hartenberg form,
 *     T_{i-1,i} = Rz(theta_i) * Tz(d_i) * Tx(a_i) * Rx(alpha_i),
 * frame 0 is B, and frame n+1 is the tool frame, T_{n,n+1} = the tool
 * offset. Units: mm and rad everywhere.
 *
 * Link points. The paper represents the arm by four link vectors (Fig. 8):
 * m = 1..4 runs from link point m-1 to link point m, and link point k is the
 * origin of frame point_frame[k]. For the PA-10 the five points are base,
 * shoulder, elbow, wrist and tip (the tool point). */
#ifndef UWMP_ARM_H
#define UWMP_ARM_H

#include <stdbool.h>

#include "uwmp/config.h"
#include "uwmp/error.h"

#define UWMP_ARM_LINKS 4                          /* the paper's link vectors, m = 1..4 */
#define UWMP_ARM_POINTS (UWMP_ARM_LINKS + 1)      /* base, shoulder, elbow, wrist, tip */
#define UWMP_ARM_MAX_FRAMES (UWMP_MAX_JOINTS + 2) /* B, n DH frames, tool */

/* Drag coefficient of a circular cylinder across the flow, eq. (6): 1.2 for
 * 1e4 < Re < 2e5 (subcritical; the links at 0.05..1 m/s, d ~ 0.1 m), White,
 * Fluid Mechanics, Table 7.2 (docs/collide-drag.md). */
#define UWMP_DEFAULT_DRAG_CD 1.2

/* A rigid transform: p = R x + t. R is row-major 3x3. "A in B" maps A's
 * coordinates into B's. */
typedef struct {
    double r[9];
    double t_mm[3];
} uwmp_pose_t;

/* One row of the standard DH table. */
typedef struct {
    double alpha_rad; /* twist about x_i */
    double a_mm;      /* length along x_i */
    double d_mm;      /* offset along z_{i-1} */
} uwmp_dh_t;

/* The model. Immutable once validated; every core function takes it const.
 * Nothing outside uwmp_arm_default_pa10() holds PA-10 numbers. */
typedef struct {
    char name[32];                     /* model name, e.g. "pa10-7c" (URDF robot name) */
    int num_joints;                    /* n, 1..UWMP_MAX_JOINTS; the planner wants 7 */
    int redundant_joint;               /* 0-based index of the joint fixed at N values (theta3 -> 2) */
    uwmp_dh_t dh[UWMP_MAX_JOINTS];     /* standard DH, see above */
    double lower_rad[UWMP_MAX_JOINTS]; /* joint limits, inclusive, |limit| <= 2 pi */
    double upper_rad[UWMP_MAX_JOINTS];
    double
        max_velocity_rad_s[UWMP_MAX_JOINTS]; /* |dq/dt| limit, > 0 (timing.h; URDF <limit velocity>) */
    double max_acceleration_rad_s2[UWMP_MAX_JOINTS]; /* |d2q/dt2| limit, > 0 (timing.h) */
    double max_effort_nm[UWMP_MAX_JOINTS];           /* URDF <limit effort>; not used by the planner */
    int point_frame[UWMP_ARM_POINTS];      /* link point k = origin of this frame (0..n+1), increasing */
    double link_radius_mm[UWMP_ARM_LINKS]; /* collision radius of link vector m (capsule) */
    /* Drag (eq. 6-9): each link vector is a cylinder of this diameter and
     * length; its projected area across the flow is
     * a_m = drag_diameter_mm * drag_length_mm (eq. 8's a_j), and
     * A_m = a_m sin(angle between link and flow). */
    double drag_diameter_mm[UWMP_ARM_LINKS];
    double drag_length_mm[UWMP_ARM_LINKS];
    double drag_cd[UWMP_ARM_LINKS]; /* C_D of eq. (6), UWMP_DEFAULT_DRAG_CD */
    uwmp_pose_t tool;               /* tool frame in the last DH frame (flange) */
} uwmp_arm_t;

/* The Mitsubishi PA-10 7C (standard DH: alpha = -pi/2, pi/2, -pi/2, pi/2,
 * -pi/2, pi/2, 0; d = 317, 0, 450, 0, 480, 0, 70 mm; a = 0; limits +-177,
 * +-91, +-174, +-137, +-255, +-165, +-255 deg), link radii 60, 50, 45, 40
 * mm, no tool offset. At the zero pose the tip is at (0, 0, 1317) mm in B.
 * Joint speeds (Mitsubishi's figures, docs/arm.md): 1, 1, 2, 2, 2 pi, 2 pi,
 * 2 pi rad/s (S1 S2 / S3 E1 / E2 W1 W2); accelerations twice that per
 * second (full speed in 0.5 s: no published figure, docs/arm.md). */
void uwmp_arm_default_pa10(uwmp_arm_t *arm);

/* The one validation every entry point relies on: finite numbers, n in
 * range, lower <= upper within +-2 pi, increasing link-point frames, positive
 * radii and drag data, an orthonormal tool rotation. */
uwmp_err_t uwmp_arm_validate(const uwmp_arm_t *arm, uwmp_fault_t *fault);

/* Index of the first joint outside its limits, or -1 when all are within. */
int uwmp_arm_first_outside_limits(const uwmp_arm_t *arm, const double q_rad[]);

/* Area a_m of eq. (8) of link vector m (0-based), mm^2. */
double uwmp_arm_drag_area_mm2(const uwmp_arm_t *arm, int link);

/* ---- poses ---- */
void uwmp_pose_identity(uwmp_pose_t *pose);
/* From x y z mm and URDF roll pitch yaw rad (the form of base_pose). */
void uwmp_pose_from_xyz_rpy(uwmp_pose_t *pose, const double xyz_mm[3], const double rpy_rad[3]);
void uwmp_pose_rpy(const uwmp_pose_t *pose, double rpy_rad[3]);
/* out = a * b (b's frame expressed through a). out may alias a or b. */
void uwmp_pose_mul(const uwmp_pose_t *a, const uwmp_pose_t *b, uwmp_pose_t *out);
void uwmp_pose_inverse(const uwmp_pose_t *a, uwmp_pose_t *out);
void uwmp_pose_apply(const uwmp_pose_t *a, const double p_mm[3], double out_mm[3]);
/* Distance between two poses: translation (mm) and rotation angle (rad). */
void uwmp_pose_error(const uwmp_pose_t *a, const uwmp_pose_t *b, double *err_mm, double *err_rad);

/* ---- forward kinematics ---- */
typedef struct {
    int num_frames;                         /* n + 2 */
    uwmp_pose_t frame[UWMP_ARM_MAX_FRAMES]; /* 0: B itself, i: DH frame i, n+1: tool */
    double point_mm[UWMP_ARM_POINTS][3];    /* link points: base, shoulder, elbow, wrist, tip */
} uwmp_fk_t;

/* Every frame and link point for joints q_rad[0..n-1]. With base_in_w NULL
 * the result is in B; otherwise in W (frame[0] is then base_in_w itself).
 * Joint limits are not checked here (see uwmp_arm_first_outside_limits). */
void uwmp_arm_fk(const uwmp_arm_t *arm, const double q_rad[], const uwmp_pose_t *base_in_w,
                 uwmp_fk_t *out);

/* The tool pose only, in B: the IK's inverse. */
void uwmp_arm_fk_tool(const uwmp_arm_t *arm, const double q_rad[], uwmp_pose_t *tool_in_b);

/* Geometric Jacobian of the tool point in B: rows vx vy vz (mm/rad) and
 * wx wy wz (rad/rad), column j for joint j; columns >= n are zero. */
void uwmp_arm_jacobian(const uwmp_arm_t *arm, const double q_rad[], double j[6 * UWMP_MAX_JOINTS]);

_Static_assert(UWMP_MAX_JOINTS == 7, "the linalg shim's Jacobian is 6x7");

#endif /* UWMP_ARM_H */
