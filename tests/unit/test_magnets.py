"""Magnet bearing force and stiffness from geometry: two methods, Earnshaw, dipole limit, symmetry."""

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mb_sim.design import magnets
from mb_sim.design.magnets import (
    GEOMETRY_NAMES,
    MU0,
    GeometryError,
    axial_force,
    force_on_inner_ring,
    force_table,
    radial_force,
    ring_geometry,
    stiffness_from_geometry,
)
from mb_sim.magnets_cli import magnets_command
from mb_sim.params import default_params

CHAPTER2 = {name: default_params()[name] for name in GEOMETRY_NAMES}


@pytest.mark.parametrize("dx, dz", [(1e-4, 0.0), (3e-4, 0.0), (1e-4, 2e-4), (3e-4, 3e-4)])
def test_charge_and_magpylib_forces_agree(dx, dz):
    charge = force_on_inner_ring(CHAPTER2, dx, dz, method="charge")
    dipole_cells = force_on_inner_ring(CHAPTER2, dx, dz, method="magpylib")
    assert_allclose(dipole_cells[0], charge[0], rtol=0.02)
    if dz != 0.0:
        assert_allclose(dipole_cells[2], charge[2], rtol=0.02)


def test_charge_and_magpylib_stiffness_agree():
    result = stiffness_from_geometry(CHAPTER2, method="charge", compare=True)
    for name in ("k_radial_n_per_m", "k_axial_n_per_m"):
        row = result.comparison[name]
        assert_allclose(row["magpylib"], row["charge"], rtol=0.02)
    assert result.k_radial_n_per_m > 0  # repelling nested rings centre the rotor radially


@pytest.mark.parametrize("dz", [0.0, 2e-4])
def test_earnshaw_axial_stiffness_is_minus_twice_radial(dz):
    # coaxial rings: k_x = k_y by symmetry, and k_x + k_y + k_z = 0 in free space
    result = stiffness_from_geometry({**CHAPTER2, "Dz": dz}, compare=False)
    assert result.k_axial_n_per_m < 0
    assert_allclose(result.k_axial_n_per_m, -2.0 * result.k_radial_n_per_m, rtol=0.01)


def _coaxial_dipole_force(geom, distance):
    volume_inner = np.pi * (geom.inner_r2**2 - geom.inner_r1**2) * geom.height
    volume_outer = np.pi * (geom.outer_r2**2 - geom.outer_r1**2) * geom.height
    m_inner, m_outer = geom.Br / MU0 * volume_inner, geom.Br / MU0 * volume_outer
    return 3.0 * MU0 * m_inner * m_outer / (2.0 * np.pi * distance**4)


@pytest.mark.parametrize("method", ["charge", "magpylib"])
def test_far_apart_rings_approach_dipole_dipole_force(method):
    geom = ring_geometry(CHAPTER2)
    errors = []
    for distance in (0.1, 0.2):
        # inner ring far below the outer one, both magnetised up: they attract, the inner ring is pulled up
        fz = axial_force(CHAPTER2, distance, method=method)
        errors.append(fz / _coaxial_dipole_force(geom, distance) - 1.0)
    assert abs(errors[1]) < 0.005  # size/distance = 0.05: finite-size correction ~ (0.05)^2
    # that correction is second order in size/distance: halving it at double the distance divides it by 4
    assert 3.5 < errors[0] / errors[1] < 4.5


def test_radial_force_is_odd_in_displacement_and_zero_at_centre():
    for dz in (0.0, 2e-4):
        forward = force_on_inner_ring(CHAPTER2, 2e-4, dz)
        backward = force_on_inner_ring(CHAPTER2, -2e-4, dz)
        assert_allclose(backward[0], -forward[0], rtol=1e-9)
        assert_allclose(backward[2], forward[2], rtol=1e-9)
        assert abs(forward[1]) < 1e-9 * abs(forward[0])
        assert abs(radial_force(CHAPTER2, 0.0, dz)) < 1e-9


def test_axial_force_sign_convention_and_odd_in_offset():
    # Dz > 0: inner ring lower than the outer ring; the repulsion pushes it further down (preload, Fz < 0)
    down = axial_force(CHAPTER2, 2e-4)
    up = axial_force(CHAPTER2, -2e-4)
    assert down < 0
    assert_allclose(up, -down, rtol=1e-9)
    assert abs(axial_force(CHAPTER2, 0.0)) < 1e-9


def test_charge_quadrature_converged_near_touchdown():
    geom = ring_geometry(CHAPTER2)
    dx = 0.98 * geom.radial_gap
    coarse = magnets._force_charge(geom, dx, 1e-4)
    fine = magnets._force_charge(geom, dx, 1e-4, resolution=2 * magnets.CHARGE_RESOLUTION, n_gl=12)
    assert_allclose(coarse, fine, rtol=1e-4, atol=1e-9)


def test_force_table_shapes_and_axial_column():
    table = force_table(CHAPTER2, displacements=[0.0, 1e-4, 2e-4], dz_values=[0.0, 2e-4])
    assert table.fx_n.shape == (2, 3)
    assert_allclose(table.axial_force_vs_dz_n(), [axial_force(CHAPTER2, 0.0), axial_force(CHAPTER2, 2e-4)],
                    atol=1e-12)
    json.dumps(table.to_dict())
    fig = table.plot_radial_force()
    assert fig.axes[0].get_xlabel().startswith("radial displacement")


def test_bad_input_names_the_parameter():
    with pytest.raises(GeometryError, match="dx"):
        radial_force(CHAPTER2, 5e-4)
    with pytest.raises(GeometryError, match="ring_outer_id"):
        ring_geometry({**CHAPTER2, "ring_outer_id": 5e-3})
    with pytest.raises(GeometryError, match="method"):
        stiffness_from_geometry(CHAPTER2, method="fea")


def test_cli_json_and_bad_input(capsys):
    assert magnets_command(["--preset", "wang2005", "--set", "Dz=1e-4", "--no-table", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["dz_m"] == 1e-4
    assert_allclose(out["k_radial_rotor_n_per_m"], 2 * out["k_radial_n_per_m"])
    assert out["fz_n"] < 0
    assert magnets_command(["--set", "ring_outer_id=5e-3", "--no-table"]) == 2
    assert "ring_outer_id" in capsys.readouterr().err


def test_preset_option_takes_k_from_the_geometry():
    """k_from_geometry = 1 replaces k by one bearing unit's stiffness; a charge model's force goes as Br^2."""
    from mb_sim.params import resolve_params
    p = resolve_params("wang2005_geometry")
    assert p["k"] == pytest.approx(stiffness_from_geometry(p, compare=False).k_radial_n_per_m, rel=1e-12)
    weaker = resolve_params("wang2005_geometry", {"Br": 1.2})
    assert weaker["k"] / p["k"] == pytest.approx((1.2 / 1.32) ** 2, rel=1e-9)
    assert resolve_params("wang2005", {"Br": 1.2})["k"] == 774.0  # off by default: k as given
