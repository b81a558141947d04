"""Compiled fixed-step RK4 integrator of the rotor (numba).

The right-hand side ``_rhs`` inlines the element reference functions of ``bearing``, ``pivot``, ``unbalance``,
``motor``, ``hammer``, ``magnetic_force`` and ``absorber`` and the Newton-Euler equations of ``rotor`` as scalar code (a unit
test holds it to ``reference.reference_rhs``).  The state has a scenario axis: ``y[NY, NS]``, parameters ``P[NPK, NS]``; the
innermost loops run over scenarios so one call advances many scenarios together and a single run is the case
``NS = 1``.  RK4 with a fixed step as in the dissertation (eqs. 38-43); the quaternion is renormalised after
every step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .rotor import NY

# Kernel parameter rows, in order; the names are those of mb_sim.params except the derived rows at the end.
KERNEL_PARAMS = (
    "m", "Ip", "It", "mu", "Fa", "k", "k_c", "c", "U", "l_up", "l_low", "l3", "r_f", "l_e", "h_laser", "a_c",
    "b_v", "g", "pivot_stiffness", "pivot_damping", "friction_v_reg", "speed_kp", "speed_ki", "torque_max",
    "clearance", "umf_2x", "umf_3x", "l_umf", "axial_6x", "axial_12x", "absorber_mass", "absorber_stiffness",
    "absorber_damping", "absorber_coupling", "absorber_height", "bias_force", "rolling_torque",
    # derived / run-time rows
    "unbalance_cos", "unbalance_sin", "umf_2x_cos", "umf_2x_sin", "umf_3x_cos", "umf_3x_sin", "axial_6x_cos",
    "axial_6x_sin", "axial_12x_cos", "axial_12x_sin", "commanded_rate", "hammer_start", "hammer_duration",
    "hammer_peak", "hammer_dx", "hammer_dy", "hammer_z",
)
(P_M, P_IP, P_IT, P_MU, P_FA, P_K, P_KC, P_C, P_U, P_LUP, P_LLOW, P_L3, P_RF, P_LE, P_HL, P_AC, P_BV, P_G,
 P_KP, P_CP, P_VREG, P_SKP, P_SKI, P_TMAX, P_CLEAR, P_UMF2, P_UMF3, P_LUMF, P_AX6, P_AX12, P_MA, P_KA, P_CA, P_KAB, P_LA,
 P_FBIAS, P_ROLL, P_UCOS, P_USIN,
 P_U2COS, P_U2SIN, P_U3COS, P_U3SIN, P_A6COS, P_A6SIN, P_A12COS, P_A12SIN, P_CMD, P_HT0, P_HT, P_HPEAK, P_HDX,
 P_HDY, P_HZ) = range(len(KERNEL_PARAMS))
NPK = len(KERNEL_PARAMS)

# Diagnostics rows written by _rhs when asked.
D_DRIVE, D_LOSS, D_NORMAL, D_BFX, D_BFY, D_HAMMER = range(6)
NDIAG = 6

TRUTH_CHANNELS = [
    ("laser_x", "m"), ("laser_y", "m"), ("accel_x", "m/s^2"), ("accel_y", "m/s^2"),
    ("cm_x", "m"), ("cm_y", "m"), ("cm_z", "m"), ("tilt_x", "rad"), ("tilt_y", "rad"),
    ("spin_angle", "rad"), ("speed_hz", "Hz"), ("drive_torque", "N m"), ("friction_torque", "N m"),
    ("pivot_normal_force", "N"), ("hammer_force", "N"), ("bearing_force_x", "N"), ("bearing_force_y", "N"),
    ("upper_gap_radial", "m"), ("lower_gap_radial", "m"),
]
NCH = len(TRUTH_CHANNELS)
CHANNEL_INDEX = {name: i for i, (name, _) in enumerate(TRUTH_CHANNELS)}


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
def _hammer_magnitudes(P, t, out):
    for s in range(P.shape[1]):
        phase = (t - P[P_HT0, s]) / P[P_HT, s]
        out[s] = P[P_HPEAK, s] * math.sin(math.pi * phase) if 0.0 <= phase <= 1.0 else 0.0


@njit(cache=True, error_model="numpy", fastmath=True)
def _rhs(y, P, s, hammer_mag, dy, diag, want_diag):
    """Derivative of scenario column ``s`` of ``y`` into ``dy[:, s]`` (see module docstring)."""
    vx, vy, vz = y[3, s], y[4, s], y[5, s]
    qw, qx, qy, qz = y[6, s], y[7, s], y[8, s], y[9, s]
    wx, wy, wz = y[10, s], y[11, s], y[12, s]
    m, ip, it = P[P_M, s], P[P_IP, s], P[P_IT, s]
    # rotation body -> inertial; the columns needed: body x, body y (unbalance) and the axis e3
    r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    r10 = 2.0 * (qx * qy + qw * qz)
    r20 = 2.0 * (qx * qz - qw * qy)
    r01 = 2.0 * (qx * qy - qw * qz)
    r11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    r21 = 2.0 * (qy * qz + qw * qx)
    ex = 2.0 * (qx * qz + qw * qy)
    ey = 2.0 * (qy * qz - qw * qx)
    ez = 1.0 - 2.0 * (qx * qx + qy * qy)
    # inertial angular velocity
    ox = r00 * wx + r01 * wy + ex * wz
    oy = r10 * wx + r11 * wy + ey * wz
    oz = r20 * wx + r21 * wy + ez * wz
    fx = 0.0
    fy = 0.0
    fz = -(m * P[P_G, s] + P[P_FA, s])
    tx = 0.0
    ty = 0.0
    tz = 0.0
    # bearings (bearing.bearing_forces)
    k, kc, c = P[P_K, s], P[P_KC, s], P[P_C, s]
    bfx = 0.0
    bfy = 0.0
    for plane in range(2):
        zb = P[P_LUP, s] if plane == 0 else -P[P_LLOW, s]
        lx = zb * ex
        ly = zb * ey
        lz = zb * ez
        px = y[0, s] + lx
        py = y[1, s] + ly
        pvx = vx + oy * lz - oz * ly
        pvy = vy + oz * lx - ox * lz
        gx = -(k * px + kc * py) - c * pvx
        gy = -(-kc * px + k * py) - c * pvy
        bfx += gx
        bfy += gy
        tx -= lz * gy
        ty += lz * gx
        tz += lx * gy - ly * gx
    fx += bfx
    fy += bfy
    # pivot (pivot.pivot_contact)
    zc = -(P[P_L3, s] - P[P_RF, s])
    clx = zc * ex
    cly = zc * ey
    clz = zc * ez
    penetration = P[P_RF, s] - (y[2, s] + clz)
    normal = 0.0
    if penetration > 0.0:
        centre_vz = vz + ox * cly - oy * clx
        normal = max(0.0, P[P_KP, s] * penetration - P[P_CP, s] * centre_vz)
    clz -= P[P_RF, s]
    cvx = vx + oy * clz - oz * cly
    cvy = vy + oz * clx - ox * clz
    vreg = P[P_VREG, s]
    scale = -P[P_MU, s] * normal / math.sqrt(cvx * cvx + cvy * cvy + vreg * vreg)
    ffx = scale * cvx
    ffy = scale * cvy
    fx += ffx
    fy += ffy
    fz += normal
    tx += cly * normal - clz * ffy
    ty += clz * ffx - clx * normal
    tz += clx * ffy - cly * ffx
    # unbalance (unbalance.unbalance_force)
    mag = P[P_U, s] * wz * wz
    ubx = mag * P[P_UCOS, s]
    uby = mag * P[P_USIN, s]
    ux = r00 * ubx + r01 * uby
    uy = r10 * ubx + r11 * uby
    uz = r20 * ubx + r21 * uby
    le = P[P_LE, s]
    fx += ux
    fy += uy
    fz += uz
    tx += le * (ey * uz - ez * uy)
    ty += le * (ez * ux - ex * uz)
    tz += le * (ex * uy - ey * ux)
    # unbalanced magnetic force (magnetic_force.magnetic_force): cos/sin of n psi as powers of the body x axis
    # direction in the stator plane
    horizontal = math.sqrt(r00 * r00 + r10 * r10)
    c1 = r00 / horizontal
    s1 = r10 / horizontal
    c2 = c1 * c1 - s1 * s1
    s2 = 2.0 * c1 * s1
    c3 = c2 * c1 - s2 * s1
    s3 = s2 * c1 + c2 * s1
    a2 = P[P_UMF2, s]
    a3 = P[P_UMF3, s]
    mx = a2 * (c2 * P[P_U2COS, s] - s2 * P[P_U2SIN, s]) + a3 * (c3 * P[P_U3COS, s] - s3 * P[P_U3SIN, s])
    my = a2 * (s2 * P[P_U2COS, s] + c2 * P[P_U2SIN, s]) + a3 * (s3 * P[P_U3COS, s] + c3 * P[P_U3SIN, s])
    lu = P[P_LUMF, s]
    fx += mx
    fy += my
    tx -= lu * ez * my
    ty += lu * ez * mx
    tz += lu * (ex * my - ey * mx)
    c6 = c3 * c3 - s3 * s3
    s6 = 2.0 * c3 * s3
    c12 = c6 * c6 - s6 * s6
    s12 = 2.0 * c6 * s6
    fz -= P[P_AX6, s] * (c6 * P[P_A6COS, s] - s6 * P[P_A6SIN, s]) \
        + P[P_AX12, s] * (c12 * P[P_A12COS, s] - s12 * P[P_A12SIN, s])
    # bias magnet (absorber.absorber_forces): upward pull at the shaft top, radial coupling when it has mass
    ma = P[P_MA, s]
    fb = P[P_FBIAS, s]
    dy[15, s] = 0.0
    dy[16, s] = 0.0
    dy[17, s] = 0.0
    dy[18, s] = 0.0
    if ma > 0.0 or fb != 0.0:
        la = P[P_LA, s]
        tlx = la * ex
        tly = la * ey
        tlz = la * ez
        afx = 0.0
        afy = 0.0
        if ma > 0.0:
            kab = P[P_KAB, s]
            afx = kab * (y[15, s] - (y[0, s] + tlx))
            afy = kab * (y[16, s] - (y[1, s] + tly))
            dy[15, s] = y[17, s]
            dy[16, s] = y[18, s]
            dy[17, s] = (-P[P_KA, s] * y[15, s] - P[P_CA, s] * y[17, s] - afx) / ma
            dy[18, s] = (-P[P_KA, s] * y[16, s] - P[P_CA, s] * y[18, s] - afy) / ma
        fx += afx
        fy += afy
        fz += fb
        tx += tly * fb - tlz * afy
        ty += tlz * afx - tlx * fb
        tz += tlx * afy - tly * afx
    # hammer (hammer.hammer_force)
    hm = hammer_mag[s]
    hx = hm * P[P_HDX, s]
    hy = hm * P[P_HDY, s]
    hz = P[P_HZ, s]
    fx += hx
    fy += hy
    tx -= hz * ez * hy
    ty += hz * ez * hx
    tz += hz * (ex * hy - ey * hx)
    # motor (motor.motor_torque): drive from the PI speed loop, loss from pivot spin friction and b_v
    error = P[P_CMD, s] - wz
    raw = P[P_SKP, s] * error + P[P_SKI, s] * y[14, s]
    limit = P[P_TMAX, s]
    drive = min(max(raw, -limit), limit)
    winding_up = (raw > limit and error > 0.0) or (raw < -limit and error < 0.0)
    rim = wz * P[P_AC, s]
    loss = ((2.0 / 3.0) * P[P_MU, s] * normal * P[P_AC, s] + P[P_ROLL, s]) * rim / math.sqrt(rim * rim + vreg * vreg) \
        + P[P_BV, s] * wz
    # rigid body (rotor.rigid_body_rhs): torque to body frame, Euler's equations with gyroscopic term
    tbx = r00 * tx + r10 * ty + r20 * tz
    tby = r01 * tx + r11 * ty + r21 * tz
    tbz = ex * tx + ey * ty + ez * tz + (drive - loss)
    dy[0, s] = vx
    dy[1, s] = vy
    dy[2, s] = vz
    dy[3, s] = fx / m
    dy[4, s] = fy / m
    dy[5, s] = fz / m
    dy[6, s] = 0.5 * (-qx * wx - qy * wy - qz * wz)
    dy[7, s] = 0.5 * (qw * wx + qy * wz - qz * wy)
    dy[8, s] = 0.5 * (qw * wy - qx * wz + qz * wx)
    dy[9, s] = 0.5 * (qw * wz + qx * wy - qy * wx)
    dy[10, s] = (tbx - (ip - it) * wy * wz) / it
    dy[11, s] = (tby + (ip - it) * wx * wz) / it
    dy[12, s] = tbz / ip
    dy[13, s] = wz
    dy[14, s] = 0.0 if winding_up else error
    if want_diag:
        diag[D_DRIVE, s] = drive
        diag[D_LOSS, s] = loss
        diag[D_NORMAL, s] = normal
        diag[D_BFX, s] = bfx
        diag[D_BFY, s] = bfy
        diag[D_HAMMER, s] = abs(hm)


@njit(cache=True, error_model="numpy", fastmath=True)
def rhs_columns(t, y, P):
    """Derivative and diagnostics of every scenario column at time ``t`` (for tests and linearisation)."""
    ns = y.shape[1]
    dy = np.empty_like(y)
    diag = np.empty((NDIAG, ns))
    hammer_mag = np.empty(ns)
    _hammer_magnitudes(P, t, hammer_mag)
    for s in range(ns):
        _rhs(y, P, s, hammer_mag, dy, diag, True)
    return dy, diag


@njit(cache=True, error_model="numpy", fastmath=True)
def _truth(y, dy, diag, P, s, values):
    """All truth channels of column ``s`` (order of TRUTH_CHANNELS) into ``values``."""
    qw, qx, qy, qz = y[6, s], y[7, s], y[8, s], y[9, s]
    r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    r10 = 2.0 * (qx * qy + qw * qz)
    r20 = 2.0 * (qx * qz - qw * qy)
    r01 = 2.0 * (qx * qy - qw * qz)
    r11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    r21 = 2.0 * (qy * qz + qw * qx)
    ex = 2.0 * (qx * qz + qw * qy)
    ey = 2.0 * (qy * qz - qw * qx)
    ez = 1.0 - 2.0 * (qx * qx + qy * qy)
    wx, wy, wz = y[10, s], y[11, s], y[12, s]
    ox = r00 * wx + r01 * wy + ex * wz
    oy = r10 * wx + r11 * wy + ey * wz
    oz = r20 * wx + r21 * wy + ez * wz
    ax = r00 * dy[10, s] + r01 * dy[11, s] + ex * dy[12, s]
    ay = r10 * dy[10, s] + r11 * dy[11, s] + ey * dy[12, s]
    az = r20 * dy[10, s] + r21 * dy[11, s] + ez * dy[12, s]
    h = P[P_HL, s]
    lx, ly, lz = h * ex, h * ey, h * ez
    # omega x (omega x lever)
    cx = oy * lz - oz * ly
    cy = oz * lx - ox * lz
    cz = ox * ly - oy * lx
    values[0] = y[0, s] + lx
    values[1] = y[1, s] + ly
    values[2] = dy[3, s] + (ay * lz - az * ly) + (oy * cz - oz * cy)
    values[3] = dy[4, s] + (az * lx - ax * lz) + (oz * cx - ox * cz)
    values[4] = y[0, s]
    values[5] = y[1, s]
    values[6] = y[2, s]
    values[7] = math.atan2(-ey, ez)
    values[8] = math.atan2(ex, ez)
    twist = 2.0 * math.atan2(qz, qw)
    values[9] = twist + 2.0 * math.pi * np.round((y[13, s] - twist) / (2.0 * math.pi))
    values[10] = wz / (2.0 * math.pi)
    values[11] = diag[D_DRIVE, s]
    values[12] = diag[D_LOSS, s]
    values[13] = diag[D_NORMAL, s]
    values[14] = diag[D_HAMMER, s]
    values[15] = diag[D_BFX, s]
    values[16] = diag[D_BFY, s]
    values[17] = math.hypot(y[0, s] + P[P_LUP, s] * ex, y[1, s] + P[P_LUP, s] * ey)
    values[18] = math.hypot(y[0, s] - P[P_LLOW, s] * ex, y[1, s] - P[P_LLOW, s] * ey)


@njit(cache=True, error_model="numpy", fastmath=True)
def integrate(y, P, t0, dt, steps_per_sample, n_samples, record_from, channels, out, active, n_valid, touch):
    """Advance every active scenario ``n_samples * steps_per_sample`` RK4 steps of ``dt`` from ``t0``.

    Sample ``j`` (time ``t0 + j * steps_per_sample * dt``) is recorded before the steps that follow it, for
    ``j >= record_from``, into ``out[c, s, j - record_from]`` for the channel indices ``channels``.  A scenario
    whose bearing point reaches the clearance stops there: ``active[s]`` becomes False, ``touch[:, s]`` holds
    (time, plane, radial displacement) and ``n_valid[s]`` counts the samples recorded before it.

    Returns
    -------
    float
        Time reached by the scenarios still active.
    """
    ns = y.shape[1]
    k1 = np.empty_like(y)
    k2 = np.empty_like(y)
    k3 = np.empty_like(y)
    k4 = np.empty_like(y)
    stage = np.empty_like(y)
    diag = np.empty((NDIAG, ns))
    hammer_mag = np.empty(ns)
    values = np.empty(NCH)
    half = 0.5 * dt
    t = t0
    for j in range(n_samples):
        t = t0 + j * steps_per_sample * dt
        any_active = False
        for s in range(ns):
            any_active = any_active or active[s]
        if not any_active:
            break
        if j >= record_from:
            _hammer_magnitudes(P, t, hammer_mag)
            for s in range(ns):
                if active[s]:
                    _rhs(y, P, s, hammer_mag, k1, diag, True)
                    _truth(y, k1, diag, P, s, values)
                    for c in range(channels.shape[0]):
                        out[c, s, j - record_from] = values[channels[c]]
                    n_valid[s] = j - record_from + 1
        for step in range(steps_per_sample):
            ts = t0 + (j * steps_per_sample + step) * dt
            _hammer_magnitudes(P, ts, hammer_mag)
            for s in range(ns):
                _rhs(y, P, s, hammer_mag, k1, diag, False)
            for i in range(NY):
                for s in range(ns):
                    stage[i, s] = y[i, s] + half * k1[i, s]
            _hammer_magnitudes(P, ts + half, hammer_mag)
            for s in range(ns):
                _rhs(stage, P, s, hammer_mag, k2, diag, False)
            for i in range(NY):
                for s in range(ns):
                    stage[i, s] = y[i, s] + half * k2[i, s]
            for s in range(ns):
                _rhs(stage, P, s, hammer_mag, k3, diag, False)
            for i in range(NY):
                for s in range(ns):
                    stage[i, s] = y[i, s] + dt * k3[i, s]
            _hammer_magnitudes(P, ts + dt, hammer_mag)
            for s in range(ns):
                _rhs(stage, P, s, hammer_mag, k4, diag, False)
            t_next = ts + dt
            for s in range(ns):
                if not active[s]:
                    continue
                for i in range(NY):
                    y[i, s] += dt / 6.0 * (k1[i, s] + 2.0 * k2[i, s] + 2.0 * k3[i, s] + k4[i, s])
                norm = math.sqrt(y[6, s] ** 2 + y[7, s] ** 2 + y[8, s] ** 2 + y[9, s] ** 2)
                for i in range(6, 10):
                    y[i, s] /= norm
                # clearance.check_clearance
                ex = 2.0 * (y[7, s] * y[9, s] + y[6, s] * y[8, s])
                ey = 2.0 * (y[8, s] * y[9, s] - y[6, s] * y[7, s])
                upper = math.hypot(y[0, s] + P[P_LUP, s] * ex, y[1, s] + P[P_LUP, s] * ey)
                lower = math.hypot(y[0, s] - P[P_LLOW, s] * ex, y[1, s] - P[P_LLOW, s] * ey)
                if upper >= P[P_CLEAR, s] or lower >= P[P_CLEAR, s]:
                    active[s] = False
                    touch[0, s] = t_next
                    touch[1, s] = 0.0 if upper >= P[P_CLEAR, s] else 1.0
                    touch[2, s] = upper if upper >= P[P_CLEAR, s] else lower
            t = t_next
    return t


@njit(cache=True, parallel=True, error_model="numpy", fastmath=True)
def integrate_batch(y, P, t0, dt, steps_per_sample, n_samples, record_from, channels, out, active, n_valid, touch,
                    chunk):
    """``integrate`` over contiguous chunks of ``chunk`` scenarios, the chunks in parallel threads."""
    ns = y.shape[1]
    n_chunks = (ns + chunk - 1) // chunk
    for ci in prange(n_chunks):
        a = ci * chunk
        b = min(ns, a + chunk)
        yc = np.ascontiguousarray(y[:, a:b])
        pc = np.ascontiguousarray(P[:, a:b])
        oc = np.zeros((out.shape[0], b - a, out.shape[2]))
        ac = active[a:b].copy()
        nc = n_valid[a:b].copy()
        tc = np.ascontiguousarray(touch[:, a:b])
        integrate(yc, pc, t0, dt, steps_per_sample, n_samples, record_from, channels, oc, ac, nc, tc)
        y[:, a:b] = yc
        out[:, a:b, :] = oc
        active[a:b] = ac
        n_valid[a:b] = nc
        touch[:, a:b] = tc
    return t0 + n_samples * steps_per_sample * dt
