"""Compiled fixed-step RK4 integrator of the rotor (numba).

The right-hand side ``_rhs`` inlines the element reference functions of ``mb_sim.elements`` (``bearing``, ``rub``,
``pivot``, ``unbalance``, ``motor``, ``hammer``, ``magnetic_force``, ``absorber``) and the Newton-Euler equations of
``rotor`` as scalar code (a unit test holds it to ``reference.reference_rhs``). It works on a block of ``L``
scenarios stored flat, row by row (``y[i * L + lane]``): with ``L`` a compile-time constant and a loop body without
branches, the compiler turns the loop over lanes into SIMD code (the rub is compiled into the right-hand side only
for the blocks where some lane has ``touchdown = 1``). A single run is a block of one lane; the batch integrator
advances blocks of ``LANES`` scenarios, the blocks in parallel threads. Callers see scenario columns ``y[NY, NS]``
and parameter columns ``P[NPK, NS]``. RK4 with a fixed step as in the dissertation (eqs. 38-43); the quaternion is
renormalised after every step. State rows and truth channels are read by their names in ``mb_sim.state``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import literally, njit, prange

from .elements.pivot import (
    CONTENSOU_FORCE_DEN,
    CONTENSOU_FORCE_NUM,
    CONTENSOU_TORQUE_DEN,
    CONTENSOU_TORQUE_NUM,
    polynomial,
)
from .state import (
    ABSORBER_VX,
    ABSORBER_VY,
    ABSORBER_X,
    ABSORBER_Y,
    CHANNEL_INDEX,
    NCH,
    NY,
    QW,
    QX,
    QY,
    QZ,
    SPEED_INTEGRAL,
    SPIN_INTEGRAL,
    TRUTH_CHANNELS,
    VX,
    VY,
    VZ,
    WX,
    WY,
    WZ,
    X,
    Y,
    Z,
)

# Kernel parameter rows, in order; the names are those of mb_sim.params except the derived rows at the end.
KERNEL_PARAMS = (
    "m", "Ip", "It", "mu", "Fa", "k", "k_c", "c", "U", "l_up", "l_low", "l3", "r_f", "l_e", "h_laser", "a_c",
    "b_v", "g", "pivot_stiffness", "pivot_damping", "friction_v_reg", "speed_kp", "speed_ki", "torque_max",
    "clearance", "umf_2x", "umf_3x", "l_umf", "axial_6x", "axial_12x", "absorber_mass", "absorber_stiffness",
    "absorber_damping", "absorber_coupling", "absorber_height", "bias_force", "rolling_torque", "pivot_friction",
    "k_asym_up", "k_asym_low", "touchdown", "rub_stiffness", "rub_damping", "mu_rub", "rub_radius",
    # derived / run-time rows
    "unbalance_cos", "unbalance_sin", "umf_2x_cos", "umf_2x_sin", "umf_3x_cos", "umf_3x_sin", "axial_6x_cos",
    "axial_6x_sin", "axial_12x_cos", "axial_12x_sin", "commanded_rate", "hammer_start", "hammer_duration",
    "hammer_peak", "hammer_dx", "hammer_dy", "hammer_z", "inv_m", "inv_It", "inv_Ip", "inv_absorber_mass",
    "k_y_up", "k_y_low",
)
(P_M, P_IP, P_IT, P_MU, P_FA, P_K, P_KC, P_C, P_U, P_LUP, P_LLOW, P_L3, P_RF, P_LE, P_HL, P_AC, P_BV, P_G,
 P_KP, P_CP, P_VREG, P_SKP, P_SKI, P_TMAX, P_CLEAR, P_UMF2, P_UMF3, P_LUMF, P_AX6, P_AX12, P_MA, P_KA, P_CA, P_KAB,
 P_LA, P_FBIAS, P_ROLL, P_PF, P_KAUP, P_KALOW, P_TD, P_KRUB, P_CRUB, P_MURUB, P_RRUB, P_UCOS, P_USIN,
 P_U2COS, P_U2SIN, P_U3COS, P_U3SIN, P_A6COS, P_A6SIN, P_A12COS, P_A12SIN, P_CMD, P_HT0, P_HT, P_HPEAK, P_HDX,
 P_HDY, P_HZ, P_INVM, P_INVIT, P_INVIP, P_INVMA, P_KYUP, P_KYLOW) = range(len(KERNEL_PARAMS))
NPK = len(KERNEL_PARAMS)

# Diagnostics rows written by _rhs when asked.
D_DRIVE, D_LOSS, D_NORMAL, D_BFX, D_BFY, D_HAMMER, D_PFX, D_PFY, D_RUB = range(9)
NDIAG = 9

# truth channel indices, read by name from the one table of mb_sim.state
(C_LASER_X, C_LASER_Y, C_ACCEL_X, C_ACCEL_Y, C_CM_X, C_CM_Y, C_CM_Z, C_TILT_X, C_TILT_Y, C_SPIN, C_SPEED,
 C_UPPER_GAP, C_LOWER_GAP) = (CHANNEL_INDEX[name] for name in (
    "laser_x", "laser_y", "accel_x", "accel_y", "cm_x", "cm_y", "cm_z", "tilt_x", "tilt_y", "spin_angle",
    "speed_hz", "upper_gap_radial", "lower_gap_radial"))
# radial displacement of the upper and lower bearing points (the touchdown check)
GAP_CHANNELS = np.array([C_UPPER_GAP, C_LOWER_GAP])
# diagnostics row of each truth channel taken from the diagnostics (-1: not one of them)
_DIAG_ROWS = {"drive_torque": D_DRIVE, "friction_torque": D_LOSS, "pivot_normal_force": D_NORMAL,
              "hammer_force": D_HAMMER, "bearing_force_x": D_BFX, "bearing_force_y": D_BFY,
              "pivot_force_x": D_PFX, "pivot_force_y": D_PFY, "rub_normal_force": D_RUB}
DIAG_OF_CHANNEL = np.array([_DIAG_ROWS.get(name, -1) for name, _ in TRUTH_CHANNELS], dtype=np.int64)

# Scenarios per SIMD block of the batch integrator: 16 double lanes keep the compiler's vectoriser on (it leaves
# shorter loops scalar) and a block's work arrays in L1 cache.
LANES = 16


def pack_params(params, commanded_rate, pulse=None):
    """Kernel parameter column of one scenario (float64 array of length NPK)."""
    column = np.zeros(NPK)
    for i, name in enumerate(KERNEL_PARAMS[:P_UCOS]):
        column[i] = params[name]
    column[P_UCOS] = math.cos(params["unbalance_phase"])
    column[P_USIN] = math.sin(params["unbalance_phase"])
    for row, name in ((P_U2COS, "umf_2x_phase"), (P_U3COS, "umf_3x_phase"), (P_A6COS, "axial_6x_phase"),
                      (P_A12COS, "axial_12x_phase")):
        column[row] = math.cos(params[name])
        column[row + 1] = math.sin(params[name])
    column[P_CMD] = commanded_rate
    # reciprocals, so that the right-hand side multiplies instead of dividing (divisions are slow SIMD lanes)
    column[P_INVM] = 1.0 / params["m"]
    column[P_INVIT] = 1.0 / params["It"]
    column[P_INVIP] = 1.0 / params["Ip"]
    column[P_INVMA] = 1.0 / params["absorber_mass"] if params["absorber_mass"] > 0.0 else 0.0
    # stiffness of each bearing plane along Y (bearing.plane_stiffness)
    column[P_KYUP] = params["k"] * (1.0 - params["k_asym_up"])
    column[P_KYLOW] = params["k"] * (1.0 - params["k_asym_low"])
    set_pulse(column, pulse)
    return column


def set_pulse(column, pulse):
    """Write a hammer pulse (or none) into a kernel parameter column."""
    if pulse is None:
        column[P_HT0], column[P_HT], column[P_HPEAK] = 0.0, 1.0, 0.0
        column[P_HDX], column[P_HDY], column[P_HZ] = 1.0, 0.0, 0.0
    else:
        column[P_HT0], column[P_HT], column[P_HPEAK] = pulse.start_s, pulse.duration_s, pulse.peak_force_n
        column[P_HDX], column[P_HDY], column[P_HZ] = pulse.direction[0], pulse.direction[1], pulse.z_body_m


@njit(cache=True, error_model="numpy", fastmath=True)
def _hammer_magnitudes(P, t, out, L):
    for s in range(L):
        phase = (t - P[P_HT0 * L + s]) / P[P_HT * L + s]
        out[s] = P[P_HPEAK * L + s] * math.sin(math.pi * phase) if 0.0 <= phase <= 1.0 else 0.0


@njit(inline="always")
def _rotation(qw, qx, qy, qz):
    """Columns of the body -> inertial rotation of a unit quaternion.

    Columns of the body -> inertial rotation of a unit quaternion: body x (r00, r10, r20), body y (r01, r11, r21) and
    the axis e3 (ex, ey, ez).
    """
    return (1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy + qw * qz), 2.0 * (qx * qz - qw * qy),
            2.0 * (qx * qy - qw * qz), 1.0 - 2.0 * (qx * qx + qz * qz), 2.0 * (qy * qz + qw * qx),
            2.0 * (qx * qz + qw * qy), 2.0 * (qy * qz - qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy))


# the element's Horner evaluation, compiled into the right-hand side
_polynomial = njit(inline="always")(polynomial)


@njit(inline="always")
def _add_force_at(fx, fy, fz, tx, ty, tz, lx, ly, lz, gx, gy, gz):
    """Totals of force f and moment t about the CM with the force g applied at the lever l added."""
    return (fx + gx, fy + gy, fz + gz,
            tx + ly * gz - lz * gy, ty + lz * gx - lx * gz, tz + lx * gy - ly * gx)


@njit(inline="always")
def _rub_plane(px, py, vpx, vpy, spin_z, on, gap, stiffness, damping, mu, radius, vreg):
    """Rub of one bearing plane (rub.rub_forces) at the point ``p`` moving at ``v``.

    Returns the normal force, the friction force along the tangent ``t = (-n_y, n_x)``, the force's X and Y and
    the radial direction ``n``. No branch: selects only.
    """
    r = math.sqrt(px * px + py * py)
    inv = 1.0 / max(r, gap)
    nx = px * inv
    ny = py * inv
    pressed = max(0.0, stiffness * (r - gap) + damping * (nx * vpx + ny * vpy))
    normal = on * pressed if r > gap else 0.0
    slip = nx * vpy - ny * vpx + radius * spin_z
    friction = -mu * normal * slip / math.sqrt(slip * slip + vreg * vreg)
    return normal, friction, -normal * nx - friction * ny, -normal * ny + friction * nx, nx, ny


@njit(inline="always")
def _lane_rhs(y, P, hammer_mag, dy, diag, L, s, rub):
    """Derivative and diagnostics of lane ``s`` of a block (see ``_rhs``).

    ``rub`` is a constant of each call site: False leaves the rub out of the compiled code.
    """
    vx, vy, vz = y[VX * L + s], y[VY * L + s], y[VZ * L + s]
    qw, qx, qy, qz = y[QW * L + s], y[QX * L + s], y[QY * L + s], y[QZ * L + s]
    wx, wy, wz = y[WX * L + s], y[WY * L + s], y[WZ * L + s]
    m, ip, it = P[P_M * L + s], P[P_IP * L + s], P[P_IT * L + s]
    inv_m, inv_it, inv_ip = P[P_INVM * L + s], P[P_INVIT * L + s], P[P_INVIP * L + s]
    r00, r10, r20, r01, r11, r21, ex, ey, ez = _rotation(qw, qx, qy, qz)
    # inertial angular velocity
    ox = r00 * wx + r01 * wy + ex * wz
    oy = r10 * wx + r11 * wy + ey * wz
    oz = r20 * wx + r21 * wy + ez * wz
    fz = -(m * P[P_G * L + s] + P[P_FA * L + s])
    # bearings (bearing.bearing_forces): planes at +l_up and -l_low on the axis, k (1 - k_asym_*) along Y
    k, kc, c = P[P_K * L + s], P[P_KC * L + s], P[P_C * L + s]
    kya = P[P_KYUP * L + s]
    kyb = P[P_KYLOW * L + s]
    za = P[P_LUP * L + s]
    zb = -P[P_LLOW * L + s]
    pax = y[X * L + s] + za * ex
    pay = y[Y * L + s] + za * ey
    pbx = y[X * L + s] + zb * ex
    pby = y[Y * L + s] + zb * ey
    vax = vx + (oy * ez - oz * ey) * za
    vay = vy + (oz * ex - ox * ez) * za
    vbx = vx + (oy * ez - oz * ey) * zb
    vby = vy + (oz * ex - ox * ez) * zb
    gax = -(k * pax + kc * pay) - c * vax
    gay = -(-kc * pax + kya * pay) - c * vay
    gbx = -(k * pbx + kc * pby) - c * vbx
    gby = -(-kc * pbx + kyb * pby) - c * vby
    tx = -(za * gay + zb * gby) * ez
    ty = (za * gax + zb * gbx) * ez
    tz = (za * gay + zb * gby) * ex - (za * gax + zb * gbx) * ey
    fx = gax + gbx
    fy = gay + gby
    # rub at the rings (rub.rub_forces), past the clearance with touchdown 1 (factor on_rub); compiled out of
    # the blocks where no lane rubs
    vreg = P[P_VREG * L + s]
    rub_a = 0.0
    rub_b = 0.0
    rub_spin = 0.0
    if rub:
        on_rub = P[P_TD * L + s]
        gap = P[P_CLEAR * L + s]
        krub, crub, murub, rr = P[P_KRUB * L + s], P[P_CRUB * L + s], P[P_MURUB * L + s], P[P_RRUB * L + s]
        rub_a, fta, rax, ray, nax, nay = _rub_plane(pax, pay, vax, vay, oz, on_rub, gap, krub, crub, murub, rr,
                                                    vreg)
        rub_b, ftb, rbx, rby, nbx, nby = _rub_plane(pbx, pby, vbx, vby, oz, on_rub, gap, krub, crub, murub, rr,
                                                    vreg)
        fx, fy, fz, tx, ty, tz = _add_force_at(fx, fy, fz, tx, ty, tz, za * ex + rr * nax, za * ey + rr * nay,
                                               za * ez, rax, ray, 0.0)
        fx, fy, fz, tx, ty, tz = _add_force_at(fx, fy, fz, tx, ty, tz, zb * ex + rr * nbx, zb * ey + rr * nby,
                                               zb * ez, rbx, rby, 0.0)
        # the rub's torque about the rotor axis (the normal force passes through it): rub_radius F_t along Z
        rub_spin = rr * (fta + ftb) * ez
    bfx = fx
    bfy = fy
    # pivot (pivot.pivot_contact)
    zc = -(P[P_L3 * L + s] - P[P_RF * L + s])
    clx = zc * ex
    cly = zc * ey
    clz = zc * ez
    penetration = P[P_RF * L + s] - (y[Z * L + s] + clz)
    centre_vz = vz + ox * cly - oy * clx
    pressed = max(0.0, P[P_KP * L + s] * penetration - P[P_CP * L + s] * centre_vz)
    normal = pressed if penetration > 0.0 else 0.0
    clz -= P[P_RF * L + s]
    cvx = vx + oy * clz - oz * cly
    cvy = vy + oz * clx - ox * clz
    # pivot.lateral_friction_scale: Coulomb (pivot_friction 0) or the Contensou patch (1, no branch)
    law = P[P_PF * L + s]
    slip2 = cvx * cvx + cvy * cvy
    slip_reg = math.sqrt(slip2 + vreg * vreg)
    rim = wz * P[P_AC * L + s]
    t_spin = abs(rim) / slip_reg
    lateral = 1.0 + law * (_polynomial(CONTENSOU_FORCE_NUM, t_spin) / _polynomial(CONTENSOU_FORCE_DEN, t_spin)
                           - 1.0)
    scale = -P[P_MU * L + s] * normal * lateral / slip_reg
    ffx = scale * cvx
    ffy = scale * cvy
    fx, fy, fz, tx, ty, tz = _add_force_at(fx, fy, fz, tx, ty, tz, clx, cly, clz, ffx, ffy, normal)
    # unbalance (unbalance.unbalance_force)
    mag = P[P_U * L + s] * wz * wz
    ubx = mag * P[P_UCOS * L + s]
    uby = mag * P[P_USIN * L + s]
    ux = r00 * ubx + r01 * uby
    uy = r10 * ubx + r11 * uby
    uz = r20 * ubx + r21 * uby
    le = P[P_LE * L + s]
    fx, fy, fz, tx, ty, tz = _add_force_at(fx, fy, fz, tx, ty, tz, le * ex, le * ey, le * ez, ux, uy, uz)
    # unbalanced magnetic force (magnetic_force.magnetic_force): cos/sin of n psi as powers of the body x
    # axis direction in the stator plane
    inv_horizontal = 1.0 / math.sqrt(r00 * r00 + r10 * r10)
    c1 = r00 * inv_horizontal
    s1 = r10 * inv_horizontal
    c2 = c1 * c1 - s1 * s1
    s2 = 2.0 * c1 * s1
    c3 = c2 * c1 - s2 * s1
    s3 = s2 * c1 + c2 * s1
    a2 = P[P_UMF2 * L + s]
    a3 = P[P_UMF3 * L + s]
    p2c, p2s = P[P_U2COS * L + s], P[P_U2SIN * L + s]
    p3c, p3s = P[P_U3COS * L + s], P[P_U3SIN * L + s]
    umx = a2 * (c2 * p2c - s2 * p2s) + a3 * (c3 * p3c - s3 * p3s)
    umy = a2 * (s2 * p2c + c2 * p2s) + a3 * (s3 * p3c + c3 * p3s)
    lu = P[P_LUMF * L + s]
    fx, fy, fz, tx, ty, tz = _add_force_at(fx, fy, fz, tx, ty, tz, lu * ex, lu * ey, lu * ez, umx, umy, 0.0)
    c6 = c3 * c3 - s3 * s3
    s6 = 2.0 * c3 * s3
    c12 = c6 * c6 - s6 * s6
    s12 = 2.0 * c6 * s6
    fz -= P[P_AX6 * L + s] * (c6 * P[P_A6COS * L + s] - s6 * P[P_A6SIN * L + s]) \
        + P[P_AX12 * L + s] * (c12 * P[P_A12COS * L + s] - s12 * P[P_A12SIN * L + s])
    # bias magnet (absorber.absorber_forces): upward pull at the shaft top; radial coupling and the
    # absorber's own motion only when it has mass (factor ``on``)
    on = 1.0 if P[P_MA * L + s] > 0.0 else 0.0
    inv_ma = P[P_INVMA * L + s]
    fb = P[P_FBIAS * L + s]
    la = P[P_LA * L + s]
    tlx = la * ex
    tly = la * ey
    tlz = la * ez
    kab = on * P[P_KAB * L + s]
    afx = kab * (y[ABSORBER_X * L + s] - (y[X * L + s] + tlx))
    afy = kab * (y[ABSORBER_Y * L + s] - (y[Y * L + s] + tly))
    dy[ABSORBER_X * L + s] = on * y[ABSORBER_VX * L + s]
    dy[ABSORBER_Y * L + s] = on * y[ABSORBER_VY * L + s]
    ka, ca = P[P_KA * L + s], P[P_CA * L + s]
    dy[ABSORBER_VX * L + s] = (-ka * y[ABSORBER_X * L + s] - ca * y[ABSORBER_VX * L + s] - afx) * inv_ma
    dy[ABSORBER_VY * L + s] = (-ka * y[ABSORBER_Y * L + s] - ca * y[ABSORBER_VY * L + s] - afy) * inv_ma
    fx, fy, fz, tx, ty, tz = _add_force_at(fx, fy, fz, tx, ty, tz, tlx, tly, tlz, afx, afy, fb)
    # hammer (hammer.hammer_force)
    hm = hammer_mag[s]
    hx = hm * P[P_HDX * L + s]
    hy = hm * P[P_HDY * L + s]
    hz = P[P_HZ * L + s]
    fx, fy, fz, tx, ty, tz = _add_force_at(fx, fy, fz, tx, ty, tz, hz * ex, hz * ey, hz * ez, hx, hy, 0.0)
    # motor (motor.motor_torque): drive from the PI speed loop, loss from pivot spin friction, rolling
    # bearings and b_v
    error = P[P_CMD * L + s] - wz
    raw = P[P_SKP * L + s] * error + P[P_SKI * L + s] * y[SPEED_INTEGRAL * L + s]
    limit = P[P_TMAX * L + s]
    drive = min(max(raw, -limit), limit)
    winding_up = (raw > limit and error > 0.0) or (raw < -limit and error < 0.0)
    # pivot.spin_friction_factor: the spin torque of the sliding Contensou patch
    rim_reg = math.sqrt(rim * rim + vreg * vreg)
    u_slip = math.sqrt(slip2) / rim_reg
    spin = 1.0 + law * (_polynomial(CONTENSOU_TORQUE_NUM, u_slip) / _polynomial(CONTENSOU_TORQUE_DEN, u_slip)
                        - 1.0)
    loss = ((2.0 / 3.0) * P[P_MU * L + s] * normal * P[P_AC * L + s] * spin + P[P_ROLL * L + s]) \
        * rim / rim_reg + P[P_BV * L + s] * wz
    # rigid body (rotor.rigid_body_rhs): torque to body frame, Euler's equations with gyroscopic term
    tbx = r00 * tx + r10 * ty + r20 * tz
    tby = r01 * tx + r11 * ty + r21 * tz
    tbz = ex * tx + ey * ty + ez * tz + (drive - loss)
    dy[X * L + s] = vx
    dy[Y * L + s] = vy
    dy[Z * L + s] = vz
    dy[VX * L + s] = fx * inv_m
    dy[VY * L + s] = fy * inv_m
    dy[VZ * L + s] = fz * inv_m
    dy[QW * L + s] = 0.5 * (-qx * wx - qy * wy - qz * wz)
    dy[QX * L + s] = 0.5 * (qw * wx + qy * wz - qz * wy)
    dy[QY * L + s] = 0.5 * (qw * wy - qx * wz + qz * wx)
    dy[QZ * L + s] = 0.5 * (qw * wz + qx * wy - qy * wx)
    dy[WX * L + s] = (tbx - (ip - it) * wy * wz) * inv_it
    dy[WY * L + s] = (tby + (ip - it) * wx * wz) * inv_it
    dy[WZ * L + s] = tbz * inv_ip
    dy[SPIN_INTEGRAL * L + s] = wz
    dy[SPEED_INTEGRAL * L + s] = 0.0 if winding_up else error
    diag[D_DRIVE * L + s] = drive
    diag[D_LOSS * L + s] = loss - rub_spin
    diag[D_NORMAL * L + s] = normal
    diag[D_BFX * L + s] = bfx
    diag[D_BFY * L + s] = bfy
    diag[D_HAMMER * L + s] = abs(hm)
    diag[D_PFX * L + s] = ffx
    diag[D_PFY * L + s] = ffy
    diag[D_RUB * L + s] = rub_a + rub_b


@njit(cache=True, error_model="numpy", fastmath=True)
def _rhs(y, P, hammer_mag, dy, diag, L, rub):
    """Derivative of every scenario column of ``y`` into ``dy`` and its diagnostics into ``diag``.

    The loop body has no branches (selects and 0/1 factors instead), so the compiler turns the loop over
    scenarios into SIMD code: a batch advances several scenarios per instruction. ``rub`` (a compile-time
    constant, True where some lane of the block has ``touchdown = 1``, ``block_rubs``) compiles the rub in or
    leaves it out: the scenarios that do not rub keep the code and the cost they had without it.
    """
    literally(rub)
    for s in range(L):
        _lane_rhs(y, P, hammer_mag, dy, diag, L, s, rub)


@njit(cache=True, error_model="numpy", fastmath=True)
def block_rubs(P, s0, L):
    """True when one of the scenario columns ``s0 .. s0 + L - 1`` of ``P`` that exist has ``touchdown = 1``."""
    rubs = False
    for s in range(s0, min(s0 + L, P.shape[1])):
        rubs = rubs or P[P_TD, s] != 0.0
    return rubs


@njit(cache=True, error_model="numpy", fastmath=True)
def _load_block(a, s0, L, block):
    """Copy scenario columns ``s0 ..`` of ``a`` into the flat block ``block[row * L + lane]``.

    Lanes past the last column repeat the last one, so that every lane holds a valid scenario.
    """
    ns = a.shape[1]
    for i in range(a.shape[0]):
        for lane in range(L):
            block[i * L + lane] = a[i, min(s0 + lane, ns - 1)]


@njit(cache=True, error_model="numpy", fastmath=True)
def _store_block(block, s0, L, a):
    """Copy the lanes of a flat block back into the scenario columns ``s0 ..`` of ``a`` that exist."""
    for i in range(a.shape[0]):
        for lane in range(min(L, a.shape[1] - s0)):
            a[i, s0 + lane] = block[i * L + lane]


@njit(cache=True, error_model="numpy", fastmath=True)
def rhs_columns(t, y, P):
    """Derivative and diagnostics of every scenario column at time ``t`` (for tests and linearisation)."""
    ns = y.shape[1]
    dy = np.empty_like(y)
    diag = np.empty((NDIAG, ns))
    yb = np.empty(NY)
    pb = np.empty(NPK)
    dyb = np.empty(NY)
    diagb = np.empty(NDIAG)
    hammer_mag = np.empty(1)
    for s in range(ns):
        _load_block(y, s, 1, yb)
        _load_block(P, s, 1, pb)
        _hammer_magnitudes(pb, t, hammer_mag, 1)
        if block_rubs(P, s, 1):
            _rhs(yb, pb, hammer_mag, dyb, diagb, 1, True)
        else:
            _rhs(yb, pb, hammer_mag, dyb, diagb, 1, False)
        _store_block(dyb, s, 1, dy)
        _store_block(diagb, s, 1, diag)
    return dy, diag


@njit(cache=True, error_model="numpy", fastmath=True)
def _truth(y, dy, diag, P, s, L, channels, values):
    """Truth channels ``channels`` (indices into TRUTH_CHANNELS) of lane ``s`` of a block into ``values``.

    ``dy`` and ``diag`` are the derivative and diagnostics at the same state; only the channels asked for are
    computed (the steady-state runs ask for four of them at every step).
    """
    qw, qx, qy, qz = y[QW * L + s], y[QX * L + s], y[QY * L + s], y[QZ * L + s]
    r00, r10, r20, r01, r11, r21, ex, ey, ez = _rotation(qw, qx, qy, qz)
    x0 = y[X * L + s]
    y0 = y[Y * L + s]
    h = P[P_HL * L + s]
    lx, ly, lz = h * ex, h * ey, h * ez
    for c in range(channels.shape[0]):
        channel = channels[c]
        value = 0.0
        if channel == C_LASER_X:
            value = x0 + lx
        elif channel == C_LASER_Y:
            value = y0 + ly
        elif channel == C_ACCEL_X or channel == C_ACCEL_Y:
            # laser-target acceleration: a_cm + alpha x lever + omega x (omega x lever)
            wx, wy, wz = y[WX * L + s], y[WY * L + s], y[WZ * L + s]
            ox = r00 * wx + r01 * wy + ex * wz
            oy = r10 * wx + r11 * wy + ey * wz
            oz = r20 * wx + r21 * wy + ez * wz
            ax = r00 * dy[WX * L + s] + r01 * dy[WY * L + s] + ex * dy[WZ * L + s]
            ay = r10 * dy[WX * L + s] + r11 * dy[WY * L + s] + ey * dy[WZ * L + s]
            az = r20 * dy[WX * L + s] + r21 * dy[WY * L + s] + ez * dy[WZ * L + s]
            cx = oy * lz - oz * ly
            cy = oz * lx - ox * lz
            cz = ox * ly - oy * lx
            if channel == C_ACCEL_X:
                value = dy[VX * L + s] + (ay * lz - az * ly) + (oy * cz - oz * cy)
            else:
                value = dy[VY * L + s] + (az * lx - ax * lz) + (oz * cx - ox * cz)
        elif channel == C_CM_X:
            value = x0
        elif channel == C_CM_Y:
            value = y0
        elif channel == C_CM_Z:
            value = y[Z * L + s]
        elif channel == C_TILT_X:
            value = math.atan2(-ey, ez)
        elif channel == C_TILT_Y:
            value = math.atan2(ex, ez)
        elif channel == C_SPIN:
            twist = 2.0 * math.atan2(qz, qw)
            value = twist + 2.0 * math.pi * np.round((y[SPIN_INTEGRAL * L + s] - twist) / (2.0 * math.pi))
        elif channel == C_SPEED:
            value = y[WZ * L + s] / (2.0 * math.pi)
        elif channel == C_UPPER_GAP:
            value = math.hypot(x0 + P[P_LUP * L + s] * ex, y0 + P[P_LUP * L + s] * ey)
        elif channel == C_LOWER_GAP:
            value = math.hypot(x0 - P[P_LLOW * L + s] * ex, y0 - P[P_LLOW * L + s] * ey)
        elif DIAG_OF_CHANNEL[channel] >= 0:
            value = diag[DIAG_OF_CHANNEL[channel] * L + s]
        values[c] = value


@njit(cache=True, error_model="numpy", fastmath=True)
def truth_values(t, y, P):
    """Every truth channel (order of TRUTH_CHANNELS) of the single scenario column ``y[:, 0]`` at time ``t``."""
    dy, diag = rhs_columns(t, y[:, :1], P[:, :1])
    values = np.empty(NCH)
    _truth(np.ascontiguousarray(y[:, 0]), np.ascontiguousarray(dy[:, 0]), np.ascontiguousarray(diag[:, 0]),
           np.ascontiguousarray(P[:, 0]), 0, 1, np.arange(NCH), values)
    return values


@njit(cache=True, error_model="numpy", fastmath=True)
def _advance(y, P, s0, L, t0, dt, halves_per_sample, n_samples, record_from, channels, out, active, n_valid,
             touch, rub):
    """RK4 over the scenario columns ``s0 .. s0 + L - 1`` as one block of ``L`` SIMD lanes (see ``integrate``).

    ``rub``: whether the block's right-hand side holds the rub (``block_rubs``), a compile-time constant.
    """
    literally(L)
    literally(rub)
    ns = y.shape[1]
    lanes = min(L, ns - s0)
    yb = np.empty(NY * L)
    pb = np.empty(NPK * L)
    _load_block(y, s0, L, yb)
    _load_block(P, s0, L, pb)
    k1 = np.empty(NY * L)
    k2 = np.empty(NY * L)
    k3 = np.empty(NY * L)
    k4 = np.empty(NY * L)
    stage = np.empty(NY * L)
    k_mid = np.empty(NY * L)  # derivative at a step's midpoint (samples there only)
    diag = np.empty(NDIAG * L)
    hammer_mag = np.zeros(L)
    # a block without a hammer pulse keeps its hammer force at zero and skips the pulse-shape evaluations
    struck = False
    for lane in range(L):
        struck = struck or pb[P_HPEAK * L + lane] != 0.0
    values = np.empty(channels.shape[0])
    gaps = np.empty(2)
    reach = np.empty(L)
    # RK4 weight of each lane: 0 keeps a stopped (or padding) lane where it is
    gain = np.zeros(L)
    n_active = 0
    for lane in range(lanes):
        if active[s0 + lane]:
            gain[lane] = dt / 6.0
            n_active += 1
    half = 0.5 * dt
    # samples at step midpoints (odd half-step indices) exist only for an odd number of half steps per sample
    midpoints = halves_per_sample % 2 == 1
    n_steps = (n_samples * halves_per_sample) // 2
    for step in range(n_steps):
        if n_active == 0:
            break
        ts = t0 + step * dt
        if struck:
            _hammer_magnitudes(pb, ts, hammer_mag, L)
        _rhs(yb, pb, hammer_mag, k1, diag, L, rub)
        j = (2 * step) // halves_per_sample
        if j * halves_per_sample == 2 * step and j >= record_from:
            # the sample is the state at the start of the step, whose first RK4 stage is its derivative
            for lane in range(lanes):
                if gain[lane] != 0.0:
                    _truth(yb, k1, diag, pb, lane, L, channels, values)
                    for c in range(channels.shape[0]):
                        out[c, s0 + lane, j - record_from] = values[c]
                    n_valid[s0 + lane] = j - record_from + 1
        for i in range(NY * L):
            stage[i] = yb[i] + half * k1[i]
        if struck:
            _hammer_magnitudes(pb, ts + half, hammer_mag, L)
        _rhs(stage, pb, hammer_mag, k2, diag, L, rub)
        for i in range(NY * L):
            stage[i] = yb[i] + half * k2[i]
        _rhs(stage, pb, hammer_mag, k3, diag, L, rub)
        for i in range(NY * L):
            stage[i] = yb[i] + dt * k3[i]
        if struck:
            _hammer_magnitudes(pb, ts + dt, hammer_mag, L)
        _rhs(stage, pb, hammer_mag, k4, diag, L, rub)
        j = (2 * step + 1) // halves_per_sample
        if midpoints and j * halves_per_sample == 2 * step + 1 and j >= record_from:
            _midpoint_sample(yb, pb, k1, k2, k3, k4, stage, k_mid, diag, hammer_mag, struck, ts + half, dt, L,
                             lanes, gain, channels, values, out, s0, j - record_from, n_valid, rub)
        for i in range(NY):
            for lane in range(L):
                k = i * L + lane
                yb[k] += gain[lane] * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k])
        for lane in range(L):
            qw, qx, qy, qz = yb[QW * L + lane], yb[QX * L + lane], yb[QY * L + lane], yb[QZ * L + lane]
            norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
            qw /= norm
            qx /= norm
            qy /= norm
            qz /= norm
            yb[QW * L + lane], yb[QX * L + lane], yb[QY * L + lane], yb[QZ * L + lane] = qw, qx, qy, qz
            # clearance.check_clearance: squared ratio of the farther bearing point's radial displacement to
            # the gap
            ex = 2.0 * (qx * qz + qw * qy)
            ey = 2.0 * (qy * qz - qw * qx)
            lup = P_LUP * L + lane
            llow = P_LLOW * L + lane
            ux = yb[X * L + lane] + pb[lup] * ex
            uy = yb[Y * L + lane] + pb[lup] * ey
            lx = yb[X * L + lane] - pb[llow] * ex
            ly = yb[Y * L + lane] - pb[llow] * ey
            gap = pb[P_CLEAR * L + lane]
            reach[lane] = max(ux * ux + uy * uy, lx * lx + ly * ly) / (gap * gap)
        for lane in range(lanes):
            s = s0 + lane
            # touchdown 0 stops the lane at its first contact; touchdown 1 (the rub) goes on, its first
            # contact of the call recorded
            rubbing = pb[P_TD * L + lane] != 0.0
            if gain[lane] != 0.0 and reach[lane] >= 1.0 and not (rubbing and touch[0, s] != 0.0):
                # the gap channels need neither the derivative nor the diagnostics (k1, diag: placeholders)
                _truth(yb, k1, diag, pb, lane, L, GAP_CHANNELS, gaps)
                upper, lower = gaps[0], gaps[1]
                hit_upper = upper >= pb[P_CLEAR * L + lane]
                if not rubbing:
                    active[s] = False
                    gain[lane] = 0.0
                    n_active -= 1
                touch[0, s] = ts + dt
                touch[1, s] = 0.0 if hit_upper else 1.0
                touch[2, s] = upper if hit_upper else lower
    _store_block(yb, s0, L, y)


# Weights of the classical RK4 continuous extension y(t + theta dt) = y + dt sum_i b_i(theta) k_i (third order;
# Hairer, Norsett & Wanner, Solving ODEs I, II.6) at theta = 1/2: b1 = theta - 3 theta^2 / 2 + 2 theta^3 / 3,
# b2 = b3 = theta^2 - 2 theta^3 / 3, b4 = -theta^2 / 2 + 2 theta^3 / 3. At theta = 1 they are RK4's own weights.
MID_B1 = 5.0 / 24.0
MID_B23 = 1.0 / 6.0
MID_B4 = -1.0 / 24.0


@njit(cache=True, error_model="numpy", fastmath=True)
def _midpoint_sample(yb, pb, k1, k2, k3, k4, stage, k_mid, diag, hammer_mag, struck, t_mid, dt, L, lanes, gain,
                     channels, values, out, s0, column, n_valid, rub):
    """Record the truth at the midpoint of the step from ``yb`` (stages ``k1 .. k4``) into ``out[:, :, column]``.

    The state there is RK4's continuous extension at theta = 1/2, its quaternion normalised as a step's; the
    derivative and diagnostics channels come from the right-hand side at that state and ``t_mid`` (the hammer
    force at the midpoint). ``stage`` and ``k_mid`` are work arrays; the step itself is not changed.
    """
    literally(rub)
    for i in range(NY * L):
        stage[i] = yb[i] + dt * (MID_B1 * k1[i] + MID_B23 * (k2[i] + k3[i]) + MID_B4 * k4[i])
    for lane in range(L):
        qw, qx, qy, qz = stage[QW * L + lane], stage[QX * L + lane], stage[QY * L + lane], stage[QZ * L + lane]
        norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        stage[QW * L + lane], stage[QX * L + lane] = qw / norm, qx / norm
        stage[QY * L + lane], stage[QZ * L + lane] = qy / norm, qz / norm
    if struck:
        _hammer_magnitudes(pb, t_mid, hammer_mag, L)
    _rhs(stage, pb, hammer_mag, k_mid, diag, L, rub)
    for lane in range(lanes):
        if gain[lane] != 0.0:
            _truth(stage, k_mid, diag, pb, lane, L, channels, values)
            for c in range(channels.shape[0]):
                out[c, s0 + lane, column] = values[c]
            n_valid[s0 + lane] = column + 1


@njit(cache=True, error_model="numpy", fastmath=True)
def integrate(y, P, t0, dt, halves_per_sample, n_samples, record_from, channels, out, active, n_valid, touch):
    """Advance every active scenario ``n_samples * halves_per_sample / 2`` RK4 steps of ``dt`` from ``t0``.

    ``y[NY, NS]`` holds the states, ``P[NPK, NS]`` the kernel parameter columns.  The sample period is
    ``halves_per_sample`` half steps (``h``, a whole number >= 1; ``n_samples * h`` must be even, so that the
    run ends on a whole step: a caller checks it, ``simulation.half_steps_per_sample``).  Sample ``j`` (time
    ``t0 + j * h * dt / 2``) is recorded, for ``j >= record_from``, into ``out[c, s, j - record_from]`` for the
    channel indices ``channels``: at a whole step (``j h`` even) the state there; at a step's midpoint (``j h``
    odd) RK4's continuous extension at theta = 1/2 (``_midpoint_sample``, third order), which leaves the steps,
    and so the trajectory, exactly as they are at any sample rate.  A scenario whose bearing point reaches
    the clearance stops there (``touchdown = 0``): ``active[s]`` becomes False, ``touch[:, s]`` holds (time, plane,
    radial displacement) and ``n_valid[s]`` counts the samples recorded before it.  With ``touchdown = 1`` (the
    rub) it goes on, ``active[s]`` stays True and ``touch[:, s]`` holds its first contact of the call (time 0:
    none; ``touch`` comes in zeroed).
    """
    for s in range(y.shape[1]):
        if block_rubs(P, s, 1):
            _advance(y, P, s, 1, t0, dt, halves_per_sample, n_samples, record_from, channels, out, active, n_valid,
                     touch, True)
        else:
            _advance(y, P, s, 1, t0, dt, halves_per_sample, n_samples, record_from, channels, out, active, n_valid,
                     touch, False)


@njit(cache=True, parallel=True, error_model="numpy", fastmath=True)
def integrate_batch(y, P, t0, dt, halves_per_sample, n_samples, record_from, channels, out, active, n_valid,
                    touch):
    """``integrate`` for many scenarios: blocks of ``LANES`` scenarios in SIMD lanes, the blocks in threads.

    Every scenario runs through the same lane code whatever its block, so its result does not depend on
    the other scenarios of the batch (but for one thing: a block with a rubbing lane, ``touchdown = 1``, runs
    the loop that holds the rub for all its lanes, which may round the last bits of the others differently).
    """
    n_blocks = (y.shape[1] + LANES - 1) // LANES
    for block in prange(n_blocks):
        s0 = block * LANES
        if block_rubs(P, s0, LANES):
            _advance(y, P, s0, LANES, t0, dt, halves_per_sample, n_samples, record_from, channels, out, active,
                     n_valid, touch, True)
        else:
            _advance(y, P, s0, LANES, t0, dt, halves_per_sample, n_samples, record_from, channels, out, active,
                     n_valid, touch, False)
