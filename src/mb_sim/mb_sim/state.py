"""The state layout of the rotor model and its truth channels, each defined once, in one table.

Everything that touches a state vector (the elements, the compiled kernel, the drivers, the linearisation and
the tests) reads it by the names below, never by raw index; the truth channels likewise by name
(``CHANNEL_INDEX``). The compiled kernel (``mb_sim.kernel``) reads the integer indices as compile-time constants:
after a change of either table, clear numba's cache (``__pycache__/*.nbi``, ``*.nbc``) so that it recompiles.

The attitude is a unit quaternion ``q = (w, x, y, z)`` rotating body vectors into the inertial frame.
"""

from __future__ import annotations

# (group, entries, unit, meaning): the state vector is these groups, in this order.
STATE_LAYOUT = (
    ("POS", ("X", "Y", "Z"), "m", "CM position (inertial)"),
    ("VEL", ("VX", "VY", "VZ"), "m/s", "CM velocity (inertial)"),
    ("QUAT", ("QW", "QX", "QY", "QZ"), "-", "attitude quaternion w, x, y, z (body to inertial)"),
    ("OMEGA", ("WX", "WY", "WZ"), "rad/s", "body angular velocity"),
    ("SPIN_INTEGRAL", ("SPIN_INTEGRAL",), "rad",
     "integral of the spin rate wz (keeps the reported spin angle unwrapped)"),
    ("SPEED_INTEGRAL", ("SPEED_INTEGRAL",), "rad", "speed-loop integral of the speed error"),
    ("ABSORBER_POS", ("ABSORBER_X", "ABSORBER_Y"), "m",
     "bias magnet (vibration absorber) position X, Y (inertial; 0 and idle without an absorber)"),
    ("ABSORBER_VEL", ("ABSORBER_VX", "ABSORBER_VY"), "m/s", "bias magnet velocity"),
)

STATE_NAMES = tuple(name for _, entries, _, _ in STATE_LAYOUT for name in entries)
"""Name of every state entry, in state-vector order."""
STATE_INDEX = {name: i for i, name in enumerate(STATE_NAMES)}
"""State entry name -> index in the state vector."""
NY = len(STATE_NAMES)


def _group_slices():
    slices, start = {}, 0
    for group, entries, _, _ in STATE_LAYOUT:
        slices[group] = slice(start, start + len(entries))
        start += len(entries)
    return slices


STATE_GROUPS = _group_slices()
"""Group name -> slice of the state vector."""

POS = STATE_GROUPS["POS"]
VEL = STATE_GROUPS["VEL"]
QUAT = STATE_GROUPS["QUAT"]
OMEGA = STATE_GROUPS["OMEGA"]
ABSORBER_POS = STATE_GROUPS["ABSORBER_POS"]
ABSORBER_VEL = STATE_GROUPS["ABSORBER_VEL"]

X, Y, Z = (STATE_INDEX[n] for n in ("X", "Y", "Z"))
VX, VY, VZ = (STATE_INDEX[n] for n in ("VX", "VY", "VZ"))
QW, QX, QY, QZ = (STATE_INDEX[n] for n in ("QW", "QX", "QY", "QZ"))
WX, WY, WZ = (STATE_INDEX[n] for n in ("WX", "WY", "WZ"))
SPIN_INTEGRAL = STATE_INDEX["SPIN_INTEGRAL"]
SPEED_INTEGRAL = STATE_INDEX["SPEED_INTEGRAL"]
ABSORBER_X, ABSORBER_Y = STATE_INDEX["ABSORBER_X"], STATE_INDEX["ABSORBER_Y"]
ABSORBER_VX, ABSORBER_VY = STATE_INDEX["ABSORBER_VX"], STATE_INDEX["ABSORBER_VY"]

# (name, unit, meaning): the truth output channels, in output order.
TRUTH_TABLE = (
    ("laser_x", "m", "laser target X: a body point on the axis h_laser above the CM (inertial)"),
    ("laser_y", "m", "laser target Y"),
    ("accel_x", "m/s^2", "acceleration of the laser target along X"),
    ("accel_y", "m/s^2", "acceleration of the laser target along Y"),
    ("cm_x", "m", "CM position X"),
    ("cm_y", "m", "CM position Y"),
    ("cm_z", "m", "CM position Z"),
    ("tilt_x", "rad", "tilt of the rotor axis about inertial X"),
    ("tilt_y", "rad", "tilt of the rotor axis about inertial Y"),
    ("spin_angle", "rad", "spin angle, unwrapped (the twist of the attitude about the body z axis)"),
    ("speed_hz", "Hz", "spin rate wz / 2 pi"),
    ("drive_torque", "N m", "motor drive torque (speed-loop output)"),
    ("friction_torque", "N m", "torque loss about the spin axis"),
    ("pivot_normal_force", "N", "normal force of the pivot contact"),
    ("hammer_force", "N", "magnitude of the hammer force"),
    ("bearing_force_x", "N",
     "total force of both bearings on the rotor along X, with their rub when touchdown = 1 (the base feels minus "
     "it)"),
    ("bearing_force_y", "N", "total force of both bearings on the rotor along Y"),
    ("upper_gap_radial", "m",
     "radial displacement of the upper bearing point from the bearing axis (touchdown when it reaches clearance)"),
    ("lower_gap_radial", "m", "radial displacement of the lower bearing point from the bearing axis"),
    ("pivot_force_x", "N",
     "lateral (friction) force of the pivot contact on the rotor along X (the thrust plate, on the base, feels "
     "minus it)"),
    ("pivot_force_y", "N", "lateral force of the pivot contact on the rotor along Y"),
    ("rub_normal_force", "N",
     "normal force of the rub at the bearing rings, both planes summed (0 off contact and with touchdown = 0)"),
)

TRUTH_CHANNELS = [(name, unit) for name, unit, _ in TRUTH_TABLE]
"""Truth output channels (name, unit), in output order."""
CHANNEL_INDEX = {name: i for i, (name, _) in enumerate(TRUTH_CHANNELS)}
"""Truth channel name -> index in the output."""
NCH = len(TRUTH_CHANNELS)
