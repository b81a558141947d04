"""The micro ball-bearing motor (mbb_ch5): Hertz stiffness, Palmgren friction, its modes, step size and the housing
vibration both Chapter 5 motors pass to a free table."""
import math

import pytest

from mb_sim import linear
from mb_sim.design import ball_bearing as bb
from mb_sim.housing import housing_vibration, stator_force
from mb_sim.params import resolve_params
from mb_sim.simulation import RotorSimulation
from mb_sim.steady import simulate

E_PRIME = bb.MBB_681.reduced_modulus


def test_hertz_circular_contact_is_the_closed_form():
    # ball on a flat (R_x = R_y = r): Johnson, Contact Mechanics eq. 4.23: delta = (9 Q^2 / (16 R E*^2))^(1/3),
    # R = r, E* = E' / 2 for two bodies of one material
    r, q = 0.3e-3, 0.5
    expected = (9.0 * q ** 2 / (16.0 * r * (E_PRIME / 2.0) ** 2)) ** (1.0 / 3.0)
    assert bb.hertz_deflection(q, r, r, E_PRIME) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize('which', [0, 1])
def test_hertz_elliptical_contact_within_the_hamrock_brewe_approximation(which):
    # Hamrock and Brewe (1983) curve fits, stated within about 3 % over 1 <= R_y/R_x <= 100:
    # kappa = alpha^(2/pi), E = 1 + 0.5708 / alpha, F = pi/2 + 0.5968 ln(alpha)
    bearing = bb.MBB_681
    alpha, q, _ = bb.contact_angle(bearing)
    r_x, r_y = bb._contact_radii(bearing, alpha)[which]
    ratio = r_y / r_x
    assert 2.0 < ratio < 100.0
    kappa, second, first = ratio ** (2 / math.pi), 1.0 + 0.5708 / ratio, math.pi / 2 + 0.5968 * math.log(ratio)
    radius = 1.0 / (1.0 / r_x + 1.0 / r_y)
    approx = first * (9.0 / (2.0 * second * radius) * (q / (math.pi * kappa * E_PRIME)) ** 2) ** (1 / 3)
    assert bb.hertz_deflection(q, r_x, r_y, E_PRIME) == pytest.approx(approx, rel=0.03)


def test_contact_angle_carries_the_preload():
    bearing = bb.MBB_681
    alpha, q, delta = bb.contact_angle(bearing)
    assert bearing.balls * q * math.sin(alpha) == pytest.approx(bearing.preload, rel=1e-9)
    assert q == pytest.approx(bb.ball_constant(bearing, alpha) * delta ** 1.5, rel=1e-6)
    assert alpha > bearing.free_contact_angle


def test_radial_stiffness_is_the_slope_of_the_ball_set_force():
    bearing = bb.MBB_681
    h = 1e-9
    slope = (bb.radial_force(bearing, h) - bb.radial_force(bearing, -h)) / (2 * h)
    assert bb.radial_stiffness(bearing) == pytest.approx(slope, rel=1e-4)
    # the order of magnitude of a preloaded miniature bearing: a few N/um
    assert 1e6 < bb.radial_stiffness(bearing) < 2e7


def test_preset_holds_the_module_values():
    p = resolve_params('mbb_ch5')
    k = bb.radial_stiffness(bb.MBB_681)
    rolling, b_v = bb.linearised_loss(bb.MBB_681, 1850.0)
    assert p['k'] == pytest.approx(k, rel=1e-4)
    assert p['c'] == pytest.approx(bb.damping_coefficient(k), rel=1e-3)
    assert p['rolling_torque'] == pytest.approx(rolling, rel=1e-4)
    assert p['b_v'] == pytest.approx(b_v, rel=1e-4)
    assert p['mu'] == 0.0
    mmb = resolve_params('mmb_ch5')
    for name in ('m', 'Ip', 'It', 'U', 'speed_hz', 'speed_kp', 'speed_ki', 'torque_max', 'l_up', 'l_low'):
        assert p[name] == mmb[name], name


def test_radial_modes_against_the_rigid_rotor_estimate():
    p = resolve_params('mbb_ch5')
    modes = sorted(linear.modal(p, p['speed_hz']).modes, key=lambda m: m.undamped_hz)
    cylindrical = math.sqrt(2 * p['k'] / p['m']) / (2 * math.pi)
    conical = math.sqrt(2 * p['k'] * p['l_up'] ** 2 / p['It']) / (2 * math.pi)  # l_up = l_low
    assert modes[-1].undamped_hz == pytest.approx(cylindrical, rel=0.01)
    assert modes[0].undamped_hz == pytest.approx(conical, rel=0.01)
    # RK4 (stability to omega dt = 2.8): the stiffest mode well inside
    assert 2 * math.pi * modes[-1].undamped_hz * p['dt'] < 0.5


@pytest.mark.parametrize('preset, finer', [('mbb_ch5', 4), ('mmb_ch5', 2)])
def test_runout_converged_in_the_step(preset, finer):
    p = resolve_params(preset)
    coarse = simulate(p, duration_s=0.3, start='steady').to_dict()['rro_um']
    fine = simulate({**p, 'dt': p['dt'] / finer}, duration_s=0.3, start='steady').to_dict()['rro_um']
    assert coarse == pytest.approx(fine, rel=1e-3)


@pytest.mark.parametrize('rpm, tol', [(1850.0, 1e-3), (1500.0, 0.01), (2200.0, 0.01)])
def test_steady_friction_is_palmgren(rpm, tol):
    p = resolve_params('mbb_ch5', {'speed_hz': rpm / 60.0})
    m0, m1 = bb.palmgren_torque(bb.MBB_681, rpm)
    drive = simulate(p, duration_s=0.3, start='steady').drive_torque_nm
    assert drive == pytest.approx(2 * (m0 + m1), rel=tol)  # two bearings; tangent of n^(2/3) at 1850 rpm


def test_stator_force_is_the_bearing_force_without_pivot_friction():
    p = {**resolve_params('mbb_ch5'), 'h_laser': 0.0}
    block = RotorSimulation(p, start='steady').advance(500, 1e4)
    fx, fy = stator_force(p, block)
    assert max(abs(fx + block['bearing_force_x'])) < 1e-9 * max(abs(fx))
    assert max(abs(fy + block['bearing_force_y'])) < 1e-9 * max(abs(fy))


def test_housing_force_is_the_subcritical_unbalance_response():
    # the unbalance at the CM drives the cylindrical mode only; below it the stator feels
    # U W^2 / (1 - m W^2 / (2 k)): about U W^2 on the stiff ball bearings, 2 % more on the soft magnetic ones
    forces = {}
    for preset in ('mmb_ch5', 'mbb_ch5'):
        p = resolve_params(preset)
        w = 2 * math.pi * p['speed_hz']
        expected = p['U'] * w ** 2 / (1 - p['m'] * w ** 2 / (2 * p['k']))
        forces[preset] = housing_vibration(p, duration_s=0.4).force_1x_n
        assert forces[preset] == pytest.approx(expected, rel=0.005), preset
    assert forces['mmb_ch5'] > forces['mbb_ch5']
