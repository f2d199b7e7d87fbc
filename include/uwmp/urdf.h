/* URDF export of the arm model, so that ROS, MoveIt and any URDF tool see
 * the arm the planner uses.
 *
 * The chain: base_link, then revolute joints joint1..jointN (axis z, the
 * model's limits) each carrying linkI, then a fixed joint to the link `tip`
 * at the tool point. linkI is DH frame I-1 turned by theta_I, so joint I's
 * origin is the fixed part of DH row I-1, xyz = (a, 0, d), rpy = (alpha, 0,
 * 0), and joint 1's origin is zero. Each of the four link vectors is one
 * collision cylinder (the model's radius) on the link of its end point.
 * Units are URDF's: metres and radians. */
#ifndef UWMP_URDF_H
#define UWMP_URDF_H

#include <stddef.h>

#include "uwmp/arm.h"

/* Write the URDF of a validated arm into buf (NUL-terminated, truncated to
 * size). Returns the full length it needs, without the NUL, like snprintf:
 * a return >= size means buf was too small. Nothing is allocated. */
size_t uwmp_urdf_write(const uwmp_arm_t *arm, char *buf, size_t size);

#endif /* UWMP_URDF_H */
