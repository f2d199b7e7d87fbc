"""The timed motion of a uwmp trajectory, rebuilt from its waypoints (issue 16).

Between two waypoints the joints move along the straight joint segment from
rest to rest, the path parameter s in [0, 1] on a trapezoid (include/uwmp/timing.h):
ramps at a = min_j amax_j / |dq_j|, a cruise at v, T = 1 / v + v / a (a
triangle when T = 2 / sqrt(a)). Given the segment's time T (from time_s) and
the joint limits, v is the smaller root: the profile is rebuilt exactly
without knowing the planner's tip-speed rule. Used by tools/plot_plan.py and
tools/mock_controller.py. Plain Python (no numpy).
"""
import math

# The PA-10 7C's joint speed limits (docs/arm.md) and the accelerations of
# the model (full speed in 0.5 s), for trajectories that do not carry the
# limits they were timed against (a trajectory_t over LCM).
PA10_SPEED_RAD_S = (1.0, 1.0, 2.0, 2.0, 2 * math.pi, 2 * math.pi, 2 * math.pi)
PA10_ACCEL_RAD_S2 = tuple(2.0 * v for v in PA10_SPEED_RAD_S)


def segment_profile(q0, q1, duration_s, vmax=PA10_SPEED_RAD_S, amax=PA10_ACCEL_RAD_S2):
    """(T, t_a, v, a, ok) of the segment q0 -> q1 run in duration_s; ok is
    False when no profile within the acceleration limits is that fast
    (T < 2 / sqrt(a)) or its cruise breaks a speed limit."""
    moving = [(abs(b - a), vm, am) for a, b, vm, am in zip(q0, q1, vmax, amax) if b != a]
    if not moving:
        return duration_s, 0.0, 0.0, 0.0, duration_s >= 0
    accel = min(am / d for d, _, am in moving)
    rate_max = min(vm / d for d, vm, _ in moving)
    T = duration_s
    disc = accel * accel * T * T - 4.0 * accel
    ok = disc >= -1e-9 * accel * accel * T * T
    rate = 0.5 * (accel * T - math.sqrt(max(disc, 0.0)))
    ok = ok and rate <= rate_max * (1 + 1e-9)
    return T, rate / accel, rate, accel, ok


def path_at(profile, tau):
    """s and s' of a profile at time tau into the segment (clamped)."""
    T, ta, v, a, _ = profile
    t = min(max(tau, 0.0), T)
    if T <= 0:
        return (1.0 if tau > 0 else 0.0), 0.0
    if t < ta:
        return 0.5 * a * t * t, a * t
    if t <= T - ta:
        return 0.5 * a * ta * ta + v * (t - ta), v
    r = T - t
    return 1.0 - 0.5 * a * r * r, a * r


def joints_at(joints, times, t, vmax=PA10_SPEED_RAD_S, amax=PA10_ACCEL_RAD_S2):
    """The joints at time t of the motion through waypoints `joints` (lists)
    at `times` (time_s), clamped to the ends."""
    if t >= times[-1]:
        return list(joints[-1])
    i = 0
    while i + 2 < len(times) and times[i + 1] <= t:
        i += 1
    prof = segment_profile(joints[i], joints[i + 1], times[i + 1] - times[i], vmax, amax)
    s, _ = path_at(prof, t - times[i])
    return [a + s * (b - a) for a, b in zip(joints[i], joints[i + 1])]
