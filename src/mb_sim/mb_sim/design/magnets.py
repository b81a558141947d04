"""Stiffness and axial force of a passive permanent-magnet ring bearing, from its geometry.

One bearing unit is a rotating inner ring (``ring_inner_id`` .. ``ring_inner_od``) inside a stationary outer
ring (``ring_outer_id`` .. ``ring_outer_od``), both ``ring_height`` tall, both magnetised axially in the same
direction with remanence ``Br``. ``Dz`` is the axial offset of the inner ring relative to the outer one, with the
dissertation's sign: ``Dz > 0`` when the inner ring sits lower than the outer ring (its surface A below the outer
ring's surface B). Forces are those acting on the inner ring (the rotor), in the stator frame, Z up.

Two independent methods compute the force:

``"charge"``
    Equivalent magnetic charge: each ring is a pair of uniformly charged annular faces, sigma = +-Br/mu0.
    The charge-charge force is integrated over both faces; the radial integral over the outer ring's face is
    done in closed form, the inner face's radius by graded Gauss-Legendre panels, both angles by the periodic
    trapezoidal rule with nodes clustered where the gap is smallest.
``"magpylib"``
    magpylib's analytic field of the outer ring (a ``CylinderSegment``), acting on the inner ring cut into
    dipole cells (``magpylib.getFT``).

Both assume ideal rigid magnetisation (mu_r = 1) in free space, which is also what makes Earnshaw's relation
exact: k_x + k_y + k_z = 0 for the stiffnesses of the inner ring at any position.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

GEOMETRY_NAMES = ("ring_inner_id", "ring_inner_od", "ring_outer_id", "ring_outer_od", "ring_height", "Br", "Dz")
"""Names of the magnet geometry of one bearing unit (SI); their default values are those of ``mb_sim.params``."""


class GeometryError(ValueError):
    """A magnet geometry or calculation setting that the model refuses; the message names it and what is allowed."""


MU0 = 4e-7 * np.pi
METHODS = ("charge", "magpylib")
UNITS_PER_ROTOR = 2  # upper and lower bearing unit, identical (eqs. 23-26)
# Central-difference step for the stiffnesses, as a fraction of the radial gap: the force varies on the scale of
# the gap, so the truncation error is about (0.02)^2 / 6 ~ 1e-4 of the slope, far below the 2 % between methods.
STIFFNESS_STEP_PER_GAP = 0.02
# Trapezoidal nodes per unit of the integrand's analyticity half-width (charge method): error ~ exp(-value).
CHARGE_RESOLUTION = 10.0
CHARGE_GL_NODES = 8
# magpylib dipole cells: edge length as a fraction of the radial gap of the coaxial rings.
MAGPYLIB_CELL_PER_GAP = 1.0 / 3.0
_CHUNK_ELEMENTS = 2_000_000


@dataclass(frozen=True)
class RingGeometry:
    """Validated magnet geometry of one bearing unit, radii in m (from the diameters of MODEL.md)."""

    inner_r1: float
    inner_r2: float
    outer_r1: float
    outer_r2: float
    height: float
    Br: float
    Dz: float

    @property
    def radial_gap(self) -> float:
        """Radial air gap between the rings when coaxial, m."""
        return self.outer_r1 - self.inner_r2


def _check_method(method: str) -> None:
    """Refuse a force method that is not one of ``METHODS``."""
    if method not in METHODS:
        raise GeometryError(f"method={method!r}: must be one of {METHODS}")


def ring_geometry(params: Mapping[str, float] | None = None) -> RingGeometry:
    """Read and check the magnet geometry from a parameter mapping.

    Parameters
    ----------
    params : mapping, optional
        Values by the names of ``GEOMETRY_NAMES`` (SI), every one of them; other names are ignored, so a whole
        rig parameter set may be passed.

    Returns
    -------
    RingGeometry

    Raises
    ------
    GeometryError
        If a value is not a finite number or the rings are not nested with a positive gap.
    """
    missing = [name for name in GEOMETRY_NAMES if name not in (params or {})]
    if missing:
        raise GeometryError(f"ring geometry: {', '.join(missing)} missing (the defaults are in mb_sim.params)")
    values = {name: params[name] for name in GEOMETRY_NAMES}
    for name in GEOMETRY_NAMES:
        try:
            values[name] = float(values[name])
        except (TypeError, ValueError):
            raise GeometryError(f"{name}={values[name]!r}: must be a number") from None
        if not np.isfinite(values[name]):
            raise GeometryError(f"{name}={values[name]!r}: must be finite")
    for name in ("ring_inner_od", "ring_outer_id", "ring_outer_od", "ring_height", "Br"):
        if values[name] <= 0:
            raise GeometryError(f"{name}={values[name]!r}: must be > 0")
    if values["ring_inner_id"] < 0:
        raise GeometryError(f"ring_inner_id={values['ring_inner_id']!r}: must be >= 0")
    for lower, upper in (("ring_inner_id", "ring_inner_od"), ("ring_inner_od", "ring_outer_id"),
                         ("ring_outer_id", "ring_outer_od")):
        if not values[lower] < values[upper]:
            raise GeometryError(
                f"{upper}={values[upper]!r}: must be > {lower}={values[lower]!r} (nested rings with a radial gap)")
    return RingGeometry(values["ring_inner_id"] / 2, values["ring_inner_od"] / 2, values["ring_outer_id"] / 2,
                        values["ring_outer_od"] / 2, values["ring_height"], values["Br"], values["Dz"])


def _check_displacement(geom: RingGeometry, dx: float) -> float:
    dx = float(dx)
    if not np.isfinite(dx) or abs(dx) >= geom.radial_gap:
        raise GeometryError(
            f"radial displacement dx={dx!r} m: must be finite and inside the radial gap "
            f"|dx| < {geom.radial_gap:g} m (the rings touch there)")
    return dx


def _graded_radial_nodes(r_lo: float, r_hi: float, scale: float, n_gl: int):
    """Gauss-Legendre panels on [r_lo, r_hi], graded toward r_hi.

    Gauss-Legendre panels on [r_lo, r_hi], graded toward r_hi: each panel no longer than its distance to a
    near-singularity lying ``scale`` beyond r_hi, so every panel converges geometrically.
    """
    width = r_hi - r_lo
    edges = [0.0]
    while edges[-1] < width:
        edges.append(min(width, 2.0 * edges[-1] + scale))
    edges = np.asarray(edges)
    x, w = np.polynomial.legendre.leggauss(n_gl)
    lo, hi = edges[:-1, None], edges[1:, None]
    depth = (0.5 * (hi - lo) * x + 0.5 * (hi + lo)).ravel()
    weights = (0.5 * (hi - lo) * w).ravel()
    return r_hi - depth, weights


def _clustered_angles(n: int, beta: float, center: float):
    """Periodic trapezoidal nodes on the circle, denser by 1/beta at ``center`` (phi = 2 atan(beta tan(t/2)))."""
    t = 2.0 * np.pi * np.arange(n) / n
    phi = center + 2.0 * np.arctan2(beta * np.sin(t / 2), np.cos(t / 2))
    dphi_dt = beta / (np.cos(t / 2) ** 2 + beta**2 * np.sin(t / 2) ** 2)
    return phi, (2.0 * np.pi / n) * dphi_dt


def _face_pair_force(geom: RingGeometry, dx: float, h: float, resolution: float, n_gl: int) -> np.ndarray:
    """Integral of (P - Q)/|P - Q|^3 over P on an inner-ring face and Q on an outer-ring face ``h`` below it."""
    gap = geom.radial_gap
    # analyticity half-widths (in angle) of the kernel where the faces are closest and farthest apart
    near = np.hypot(gap - abs(dx), h) / geom.inner_r2
    far = np.hypot(gap + abs(dx), h) / geom.inner_r2
    beta = np.sqrt(near / far)  # balances the node density at both ends of the clustering map
    n_phi = max(16, int(np.ceil(resolution / np.sqrt(near * far))))
    center = 0.0 if dx >= 0 else np.pi
    r1, wr1 = _graded_radial_nodes(geom.inner_r1, geom.inner_r2, np.hypot(gap - abs(dx), h), n_gl)
    phi1, wphi1 = _clustered_angles(n_phi, beta, center)
    phi2, wphi2 = _clustered_angles(n_phi, beta, center)
    px = (dx + r1[:, None] * np.cos(phi1)).ravel()
    py = (r1[:, None] * np.sin(phi1)).ravel()
    w1 = (wr1[:, None] * r1[:, None] * wphi1).ravel()
    c2, s2 = np.cos(phi2), np.sin(phi2)
    total = np.zeros(3)
    chunk = max(1, _CHUNK_ELEMENTS // n_phi)
    for start in range(0, px.size, chunk):
        x, y, w = px[start:start + chunk, None], py[start:start + chunk, None], w1[start:start + chunk, None]
        along = x * c2 + y * s2  # P_xy . e(phi2)
        across = -x * s2 + y * c2  # P_xy . e_perp(phi2)
        delta = across * across + h * h
        ua, ub = geom.outer_r1 - along, geom.outer_r2 - along  # > 0: the inner face lies inside the outer one
        sa, sb = np.sqrt(ua * ua + delta), np.sqrt(ub * ub + delta)
        # closed-form integrals over the outer face's radius of u^k / D^(3/2), written without 1/delta
        j0 = 1.0 / (sa * (sa + ua)) - 1.0 / (sb * (sb + ub))
        j1 = 1.0 / sa - 1.0 / sb
        j2 = np.log((ub + sb) / (ua + sa)) - ub / sb + ua / sa
        radial_part = -(j2 + along * j1)
        perp_part = j1 + along * j0
        weight = w * wphi2
        total += (np.sum(weight * (radial_part * c2 - across * perp_part * s2)),
                  np.sum(weight * (radial_part * s2 + across * perp_part * c2)),
                  np.sum(weight * h * perp_part))
    return total


def _force_charge(geom: RingGeometry, dx: float, dz: float, resolution: float = CHARGE_RESOLUTION,
                  n_gl: int = CHARGE_GL_NODES) -> np.ndarray:
    """Force (Fx, Fy, Fz) on the inner ring by the equivalent-charge model, N."""
    half = geom.height / 2
    force = np.zeros(3)
    for inner_sign, z_inner in ((1.0, -dz + half), (-1.0, -dz - half)):
        for outer_sign, z_outer in ((1.0, half), (-1.0, -half)):
            force += inner_sign * outer_sign * _face_pair_force(geom, dx, z_inner - z_outer, resolution, n_gl)
    return force * geom.Br**2 / (4.0 * np.pi * MU0)


def _magpylib_meshing(geom: RingGeometry, cell_per_gap: float):
    cell = cell_per_gap * geom.radial_gap
    mean_r = 0.5 * (geom.inner_r1 + geom.inner_r2)
    return (int(np.ceil(2 * np.pi * mean_r / cell)), int(np.ceil((geom.inner_r2 - geom.inner_r1) / cell)),
            int(np.ceil(geom.height / cell)))


def _force_magpylib(geom: RingGeometry, dx, dz, cell_per_gap: float = MAGPYLIB_CELL_PER_GAP) -> np.ndarray:
    """Forces (n, 3) on the inner ring at the positions (dx[i], dz[i]) by magpylib, one path, N."""
    import magpylib

    dx, dz = np.atleast_1d(np.asarray(dx, float)), np.atleast_1d(np.asarray(dz, float))
    dx, dz = np.broadcast_arrays(dx, dz)
    outer = magpylib.magnet.CylinderSegment(
        dimension=(geom.outer_r1, geom.outer_r2, geom.height, 0, 360), polarization=(0, 0, geom.Br))
    positions = np.column_stack([dx, np.zeros_like(dx), -dz])
    inner = magpylib.magnet.CylinderSegment(
        dimension=(geom.inner_r1, geom.inner_r2, geom.height, 0, 360), polarization=(0, 0, geom.Br),
        position=positions if len(positions) > 1 else positions[0])
    meshing = _magpylib_meshing(geom, cell_per_gap)
    # gradient step: 1e-5 of the system size, as magpylib recommends
    force, _ = magpylib.getFT(outer, inner, eps=1e-5 * geom.outer_r2, meshing=meshing, squeeze=False)
    return force[0, :, 0, :]


def force_on_inner_ring(params: Mapping[str, float] | None, dx: float, dz: float | None = None,
                        method: str = "charge") -> np.ndarray:
    """Force vector on the inner ring of one bearing unit.

    Parameters
    ----------
    params : mapping or None
        Magnet geometry by name (see ``ring_geometry``).
    dx : float
        Radial displacement of the inner ring along X, m; ``|dx|`` below the radial gap.
    dz : float, optional
        Axial offset in the ``Dz`` convention (positive: inner ring lower), m. Default: the parameter ``Dz``.
    method : {"charge", "magpylib"}

    Returns
    -------
    ndarray, shape (3,)
        (Fx, Fy, Fz) on the inner ring, N, Z up.
    """
    geom = ring_geometry(params)
    _check_method(method)
    dx = _check_displacement(geom, dx)
    dz = geom.Dz if dz is None else float(dz)
    if not np.isfinite(dz):
        raise GeometryError(f"dz={dz!r} m: must be finite")
    if method == "charge":
        return _force_charge(geom, dx, dz)
    return _force_magpylib(geom, dx, dz)[0]


def radial_force(params: Mapping[str, float] | None, dx: float, dz: float | None = None,
                 method: str = "charge") -> float:
    """Radial force Fx on the inner ring for a radial displacement dx along X, N (negative: restoring).

    ``dz`` is the axial offset in the ``Dz`` convention (default: the parameter ``Dz``). See
    ``force_on_inner_ring``.
    """
    return float(force_on_inner_ring(params, dx, dz, method)[0])


def axial_force(params: Mapping[str, float] | None, dz: float, dx: float = 0.0, method: str = "charge") -> float:
    """Axial force Fz on the inner ring (the rotor) at axial offset dz (``Dz`` convention), N, Z up.

    With same-direction magnetisation the rings push the inner ring further away from the centred position:
    ``dz > 0`` (inner ring lower) gives ``Fz < 0``, a downward preload. See ``force_on_inner_ring``.
    """
    return float(force_on_inner_ring(params, dx, dz, method)[2])


@dataclass
class MagnetStiffness:
    """Stiffnesses and axial force of one bearing unit at the centred radial position and offset ``dz_m``.

    ``k_radial_n_per_m = -dFx/dx`` (positive: restoring), ``k_axial_n_per_m = -dFz/dZ`` with Z the inner ring's
    height (negative: unstable); Earnshaw's relation for two magnets in free space is k_axial = -2 k_radial,
    and ``earnshaw_residual`` = (k_axial + 2 k_radial) / |k_axial|.
    """

    k_radial_n_per_m: float
    k_axial_n_per_m: float
    fz_n: float
    dz_m: float
    method: str
    step_m: float
    units_per_rotor: int = UNITS_PER_ROTOR
    comparison: dict = field(default_factory=dict)
    status: str = "ok"

    @property
    def k_radial_rotor_n_per_m(self) -> float:
        """Radial stiffness of the whole rotor (both bearing units in parallel), N/m."""
        return self.units_per_rotor * self.k_radial_n_per_m

    @property
    def earnshaw_residual(self) -> float:
        """(k_axial + 2 k_radial) / |k_axial|: zero for ideal magnets in free space."""
        return (self.k_axial_n_per_m + 2.0 * self.k_radial_n_per_m) / abs(self.k_axial_n_per_m)

    def to_dict(self) -> dict:
        """Plain-JSON dictionary of the numbers, derived ones included."""
        out = dataclasses.asdict(self)
        out["k_radial_rotor_n_per_m"] = self.k_radial_rotor_n_per_m
        out["earnshaw_residual"] = self.earnshaw_residual
        return out


def _stiffness(geom: RingGeometry, dz: float, method: str, step: float):
    _check_method(method)
    if method == "charge":
        fx_plus = _force_charge(geom, step, dz)[0]
        fx_minus = _force_charge(geom, -step, dz)[0]
        fz_up, fz_mid, fz_down = (_force_charge(geom, 0.0, d)[2] for d in (dz - step, dz, dz + step))
    else:
        f = _force_magpylib(geom, [step, -step, 0.0, 0.0, 0.0], [dz, dz, dz - step, dz, dz + step])
        fx_plus, fx_minus = f[0, 0], f[1, 0]
        fz_up, fz_mid, fz_down = f[2, 2], f[3, 2], f[4, 2]
    k_radial = -(fx_plus - fx_minus) / (2 * step)
    # the inner ring's height is Z = -dz: k_axial = -dFz/dZ = dFz/d(dz)
    k_axial = (fz_down - fz_up) / (2 * step)
    return k_radial, k_axial, fz_mid


def stiffness_from_geometry(params: Mapping[str, float] | None = None, method: str = "charge",
                            compare: bool = True) -> MagnetStiffness:
    """Radial and axial stiffness and axial force of one bearing unit at the parameter ``Dz``.

    Slopes by central differences with a step of ``STIFFNESS_STEP_PER_GAP`` times the radial gap.

    Parameters
    ----------
    params : mapping or None
        Magnet geometry by name (see ``ring_geometry``).
    method : {"charge", "magpylib"}
        Method of the reported numbers.
    compare : bool
        Also compute them by the other method; ``comparison`` then holds both methods' values and the
        relative differences (other - method) / |method|.

    Returns
    -------
    MagnetStiffness
    """
    geom = ring_geometry(params)
    _check_method(method)
    step = STIFFNESS_STEP_PER_GAP * geom.radial_gap
    k_radial, k_axial, fz = _stiffness(geom, geom.Dz, method, step)
    result = MagnetStiffness(k_radial, k_axial, fz, geom.Dz, method, step)
    if compare:
        other = METHODS[1 - METHODS.index(method)]
        ko_radial, ko_axial, fo = _stiffness(geom, geom.Dz, other, step)
        values = {"k_radial_n_per_m": (k_radial, ko_radial), "k_axial_n_per_m": (k_axial, ko_axial),
                  "fz_n": (fz, fo)}
        result.comparison = {
            name: {method: a, other: b, "relative_difference": (b - a) / abs(a) if a != 0 else None}
            for name, (a, b) in values.items()}
    return result


@dataclass
class ForceTable:
    """Forces on the inner ring of one bearing unit on a grid of radial displacement and axial offset.

    ``fx_n[i, j]`` and ``fz_n[i, j]``: radial force and axial force at ``dz_values_m[i]``,
    ``displacements_m[j]`` (Fig. 2-8 (a) and (b)); ``fx_other_n``, ``fz_other_n``: the same by the other method
    (empty when not computed). Axial force against offset at the centred position: ``axial_force_vs_dz_n()``.
    """

    displacements_m: np.ndarray
    dz_values_m: np.ndarray
    fx_n: np.ndarray
    fz_n: np.ndarray
    method: str
    other_method: str | None = None
    fx_other_n: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    fz_other_n: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    status: str = "ok"

    def axial_force_vs_dz_n(self) -> np.ndarray:
        """Axial force at the centred position for each ``dz_values_m`` (the column dx = 0), N."""
        centred = np.flatnonzero(self.displacements_m == 0.0)
        if centred.size == 0:
            raise ValueError("the table has no dx = 0 column")
        return self.fz_n[:, centred[0]]

    def max_relative_difference(self) -> float | None:
        """Largest |other - method| over the table, relative to the largest |force| of its kind."""
        if self.other_method is None:
            return None
        return float(max(np.max(np.abs(self.fx_other_n - self.fx_n)) / np.max(np.abs(self.fx_n)),
                         np.max(np.abs(self.fz_other_n - self.fz_n)) / np.max(np.abs(self.fz_n))))

    def to_dict(self) -> dict:
        """Plain-JSON dictionary (lists of floats)."""
        out = {"displacements_m": self.displacements_m.tolist(), "dz_values_m": self.dz_values_m.tolist(),
               "fx_n": self.fx_n.tolist(), "fz_n": self.fz_n.tolist(), "method": self.method,
               "other_method": self.other_method, "status": self.status,
               "max_relative_difference": self.max_relative_difference()}
        if self.other_method is not None:
            out["fx_other_n"] = self.fx_other_n.tolist()
            out["fz_other_n"] = self.fz_other_n.tolist()
        return out

    def _axes(self, ax):
        if ax is not None:
            return ax.figure, ax
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4))
        return fig, ax

    def _plot(self, values, other, ylabel, ax):
        fig, ax = self._axes(ax)
        for i, dz in enumerate(self.dz_values_m):
            line, = ax.plot(self.displacements_m * 1e3, values[i], "o-", label=f"Dz = {dz * 1e3:g} mm")
            if other.size:
                ax.plot(self.displacements_m * 1e3, other[i], "x", color=line.get_color())
        ax.set_xlabel("radial displacement of the inner ring dx, mm")
        ax.set_ylabel(ylabel)
        title = f"one bearing unit, {self.method}"
        ax.set_title(title + (f" (lines), {self.other_method} (x)" if other.size else ""))
        ax.grid(True)
        ax.legend()
        return fig

    def plot_radial_force(self, ax=None):
        """Radial force against radial displacement, one curve per Dz (Fig. 2-8 (a)). Returns the figure."""
        return self._plot(self.fx_n, self.fx_other_n, "radial force Fx, N", ax)

    def plot_axial_force(self, ax=None):
        """Axial force against radial displacement, one curve per Dz (Fig. 2-8 (b)). Returns the figure."""
        return self._plot(self.fz_n, self.fz_other_n, "axial force Fz, N (Z up)", ax)


def force_table(params: Mapping[str, float] | None = None, displacements: Sequence[float] | None = None,
                dz_values: Sequence[float] | None = None, method: str = "charge",
                compare: bool = False) -> ForceTable:
    """Radial and axial force of one bearing unit on a grid of radial displacements and axial offsets.

    Parameters
    ----------
    params : mapping or None
        Magnet geometry by name (see ``ring_geometry``).
    displacements : sequence of float, optional
        Radial displacements along X, m. Default: the dissertation's 0, 1, 2, 3, 4, 4.9 x 1e-4 m scaled to the
        radial gap (0 to 0.98 of it).
    dz_values : sequence of float, optional
        Axial offsets (``Dz`` convention), m. Default: 0 to 4e-4 m by 1e-4 m (Fig. 2-8).
    method : {"charge", "magpylib"}
    compare : bool
        Also fill the table by the other method. magpylib's dipole cells lose accuracy as the gap closes
        (see ``max_relative_difference``).

    Returns
    -------
    ForceTable
    """
    geom = ring_geometry(params)
    _check_method(method)
    if displacements is None:
        displacements = geom.radial_gap * np.array([0.0, 0.2, 0.4, 0.6, 0.8, 0.98])
    displacements = np.array([_check_displacement(geom, d) for d in displacements])
    dz_values = np.array([0.0, 1e-4, 2e-4, 3e-4, 4e-4] if dz_values is None else dz_values, float)
    if dz_values.size == 0 or not np.all(np.isfinite(dz_values)):
        raise GeometryError(f"dz_values={dz_values.tolist()!r}: must be a non-empty list of finite offsets, m")

    def fill(which):
        if which == "charge":
            forces = np.array([[_force_charge(geom, dx, dz) for dx in displacements] for dz in dz_values])
        else:
            grid_dz, grid_dx = np.meshgrid(dz_values, displacements, indexing="ij")
            forces = _force_magpylib(geom, grid_dx.ravel(), grid_dz.ravel()).reshape(grid_dx.shape + (3,))
        return forces[..., 0], forces[..., 2]

    fx, fz = fill(method)
    table = ForceTable(displacements, dz_values, fx, fz, method)
    if compare:
        table.other_method = METHODS[1 - METHODS.index(method)]
        table.fx_other_n, table.fz_other_n = fill(table.other_method)
    return table
