"""The parameter table: defaults, ranges, presets and the errors that name what is wrong."""

import math

import numpy as np
import pytest

from mb_sim.elements.motor import friction_torque
from mb_sim.linear import linear_matrices
from mb_sim.params import (
    PARAMS,
    ParameterError,
    check_params,
    default_params,
    list_presets,
    load_preset,
    parse_set_args,
    pivot_load,
    resolve_params,
    validate_value,
)

MODEL_MD_NAMES = ["m", "Ip", "It", "speed_hz", "mu", "Fa", "clearance", "k_c", "k", "c", "U", "l_up", "l_low", "l3",
                  "r_f", "l_e", "h_laser", "a_c", "b_v", "g", "ring_inner_id", "ring_inner_od", "ring_outer_id",
                  "ring_outer_od", "ring_height", "Br", "Dz"]


def test_every_model_md_name_is_declared_with_finite_bounds_and_a_valid_default():
    for name in MODEL_MD_NAMES:
        assert name in PARAMS
    for spec in PARAMS.values():
        assert math.isfinite(spec.minimum) and math.isfinite(spec.maximum) and spec.minimum < spec.maximum
        assert validate_value(spec.name, spec.default) == spec.default
        assert spec.unit and spec.source and spec.description


def test_table_2_1_values_and_derived_bearing_coefficients():
    p = default_params()
    # k per plane: m (2 pi 23.5 Hz)^2 shared by two planes; c per plane from zeta = 0.0655 (MODEL.md)
    assert p["k"] == pytest.approx(0.071 * (2 * math.pi * 23.5) ** 2 / 2, rel=2e-3)
    assert 2 * p["c"] == pytest.approx(2 * 0.0655 * math.sqrt(2 * p["k"] * p["m"]), rel=2e-3)


@pytest.mark.parametrize("preset", ["wang2005", "wang2005_geometry", "wang2005_damper", "bias_magnet_ch4"])
def test_b_v_is_the_couette_drag_of_the_motor_gap_at_the_ferrite_ring(preset):
    # Chapter 3: the 0.7 mm air gap lies at the ferrite ring's inner surface (ID 31.4 mm), over its 13.4 mm length
    radius, length, gap, mu_air = 31.4e-3 / 2, 13.4e-3, 0.7e-3, 1.81e-5
    omega = 2 * math.pi * 3840 / 60
    couette_torque = 2 * math.pi * mu_air * radius**3 * length * omega / gap
    params = resolve_params(preset, {"mu": 0.0})
    assert params["b_v"] == pytest.approx(PARAMS["b_v"].default, rel=1e-12)
    assert friction_torque(params, omega, pivot_load(params)) == pytest.approx(couette_torque, rel=1e-9)
    assert couette_torque == pytest.approx(3.39e-6, rel=0.01)  # N m at 3840 rpm (the yoke OD gave 2.2 times it)
    assert PARAMS["b_v"].assumed and "Chapter 3" in PARAMS["b_v"].source


@pytest.mark.parametrize("name, value, fragment", [
    ("m", 0.0, "'m'"), ("m", -1.0, "'m'"), ("k", float("nan"), "not finite"), ("clearance", -1e-4, "'clearance'"),
    ("mu", float("inf"), "not finite"), ("U", "abc", "not a number"),
])
def test_bad_values_are_refused_naming_parameter_value_and_range(name, value, fragment):
    with pytest.raises(ParameterError) as info:
        validate_value(name, value)
    message = str(info.value)
    assert fragment in message and name in message and "allowed" in message


def test_unknown_name_lists_close_names():
    with pytest.raises(ParameterError, match="close names: .*clearance"):
        resolve_params(overrides={"clearence": 1e-4})


def test_cross_checks_refuse_impossible_geometry():
    with pytest.raises(ParameterError, match="r_f"):
        resolve_params(overrides={"r_f": 0.02, "l3": 0.01})
    with pytest.raises(ParameterError, match="ring_outer_id"):
        resolve_params(overrides={"ring_inner_od": 8e-3})


def test_parse_set_args():
    assert parse_set_args(["k=800", " mu = 0 "]) == {"k": 800.0, "mu": 0.0}
    assert parse_set_args(["touchdown=rub", "pivot_friction=Contensou"]) == {"touchdown": 1.0, "pivot_friction": 1.0}
    assert parse_set_args(["touchdown=stop", "touchdown=1"]) == {"touchdown": 1.0}
    with pytest.raises(ParameterError, match="'touchdown': value 'crash' is not a number"):
        parse_set_args(["touchdown=crash"])
    with pytest.raises(ParameterError, match="NAME=VALUE"):
        parse_set_args(["k800"])


def test_presets_layering_and_contents():
    assert {"wang2005", "wang2005_damper"} <= set(list_presets())
    assert load_preset("wang2005") == default_params()
    damper = resolve_params("wang2005_damper", {"U": 2e-6})
    assert (damper["k"], damper["c"], damper["l_up"], damper["l_low"], damper["U"]) == (1288.0, 0.2, 3.65e-3,
                                                                                      7.85e-3, 2e-6)
    with pytest.raises(ParameterError, match="not found"):
        load_preset("no_such_preset")


def test_dt_is_bounded_for_cost_and_for_rk4_stability_of_the_pivot_contact():
    from mb_sim.params import RK4_STABILITY_LIMIT, check_run_cost
    with pytest.raises(ParameterError, match=r"'dt': value 1e-12 is out of range"):
        resolve_params("wang2005", {"dt": 1e-12})
    p = resolve_params("wang2005", {})
    omega = math.sqrt(p["pivot_stiffness"] / p["m"])  # the axial contact mode [rad/s]
    resolve_params("wang2005", {"dt": 0.99 * RK4_STABILITY_LIMIT / omega})
    with pytest.raises(ParameterError, match="beyond RK4's stability for the pivot contact mode"):
        resolve_params("wang2005", {"dt": 1.01 * RK4_STABILITY_LIMIT / omega})
    assert check_run_cost(p, 6.0) == round(6.0 / p["dt"])
    with pytest.raises(ParameterError, match=r"--duration 100000 s at dt = 1e-08 s is 1e\+13 RK4 steps"):
        check_run_cost({**p, "dt": 1e-8}, 1e5)


def test_rk4_stability_limit_is_that_of_the_method():
    """The limit is where RK4's amplification of an undamped oscillator x' = i w x reaches 1 (independent check:
    the RK4 polynomial of z = i w dt, scanned numerically)."""
    import numpy as np

    from mb_sim.params import RK4_STABILITY_LIMIT
    y = np.linspace(2.0, 3.5, 150001)
    z = 1j * y
    gain = np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)
    edge = y[np.argmax(gain > 1.0 + 1e-12)]
    assert RK4_STABILITY_LIMIT == pytest.approx(edge, abs=1e-4)


def test_dt_is_bounded_for_rk4_stability_of_the_rub_contact_when_the_rub_is_on():
    """The rub's check (params.rub_contact_eigenvalues) against an independent one: the eigenvalues of the linear
    model's state matrix with the contact springs and dampers of both planes added, the dt at which the RK4 gain
    of one of them first exceeds 1 found by bisection. They agree within 1 % (the check leaves out the bearings,
    the pivot's tilt stiffness and the gyroscopics, small beside the contact)."""
    def bisect(stable, lo=1e-7, hi=1e-3):
        for _ in range(30):
            mid = math.sqrt(lo * hi)
            lo, hi = (mid, hi) if stable(mid) else (lo, mid)
        return lo

    base = resolve_params("wang2005")

    def accepted(changes):
        try:
            check_params({**base, **changes})
            return True
        except ParameterError:
            return False

    for k_rub, c_rub in ((1e6, 50.0), (1e7, 0.0), (3e6, 400.0)):
        rub = {"touchdown": 1.0, "rub_stiffness": k_rub, "rub_damping": c_rub}
        p = resolve_params("wang2005", rub)
        mass, damping, stiffness = linear_matrices(p, p["speed_hz"])
        for z in (p["l_up"], -p["l_low"]):
            b = np.array([[1.0, 0.0, 0.0, z], [0.0, 1.0, -z, 0.0]])
            stiffness = stiffness + k_rub * b.T @ b
            damping = damping + c_rub * b.T @ b
        inverse = np.linalg.inv(mass)
        a = np.block([[np.zeros((4, 4)), np.eye(4)], [-inverse @ stiffness, -inverse @ damping]])
        eigenvalues = np.linalg.eigvals(a)
        independent = bisect(lambda dt: np.all(np.abs(1 + (z := eigenvalues * dt) + z**2 / 2 + z**3 / 6
                                                      + z**4 / 24) <= 1.0 + 1e-12))
        assert bisect(lambda dt: accepted({**rub, "dt": dt})) == pytest.approx(independent, rel=0.01)
        # with the default stop the rub's settings do not bound dt
        check_params({**base, "rub_stiffness": k_rub, "rub_damping": c_rub, "dt": 1.05 * independent})
    resolve_params("wang2005", {"touchdown": 1.0})  # the defaults are stable at the default step
    with pytest.raises(ParameterError, match="'dt'.*rub contact mode"):
        resolve_params("wang2005", {"touchdown": 1.0, "rub_stiffness": 1e8})
    with pytest.raises(ParameterError, match="'touchdown'.*0 \\(stop\\) or 1 \\(rub\\)"):
        resolve_params("wang2005", {"touchdown": 0.5})
