"""The hammer test at rest (Chapter 2; Chapter 3 with the damping device): log-decrement damping.

Each impulse point's damping estimate is set beside the linearised model of the same parameters (the pivot free
to slide when mu = 0, as the dissertation's identification k = m wn^2 assumes; pinned otherwise), and the first
run's radial stiffness from the ring geometry beside the identified one.
"""

from __future__ import annotations

from mb_analysis.damping import log_decrement
from mb_campaigns.procedures import points
from mb_campaigns.report import figures
from mb_campaigns.report.page import ACCELEROMETER, window_of
from mb_campaigns.report.values import number_or_none, row
from mb_sim import linear
from mb_sim.design.magnets import stiffness_from_geometry

POINTS = {'impulse': points.drive_impulse}

#: Record after an impulse shown when the campaign gave no window for it [s].
FALLBACK_DECAY_S = 2.0

#: The dissertation's values: (quantity, value, unit, where it is given).
FN_HZ = ("natural frequency (impulse test, sliding pivot)", 23.5, "Hz", "Table 2-1 / section 2.3")
ZETA = ("damping ratio (impulse test, log decrement)", 0.0655, "-", "Table 2-1 / section 2.3")
K_N_PER_M = ("radial stiffness of the rotor, k = m wn^2", 1548.0, "N/m", "Table 2-1")
DAMPER_ZETA_MEASURED = ("damping ratio with the damping device, measured", 0.1401, "-", "Chapter 3")
DAMPER_ZETA_COMPUTED = ("damping ratio with the damping device, computed (eqs. 44-45)", 0.1170, "-",
                        "Chapter 3, eqs. 44-45")
DAMPER_FN_MEASURED = ("natural frequency with the damping device, measured", 21.75, "Hz", "Chapter 3")
DAMPER_FN_COMPUTED = ("natural frequency with the damping device, computed (eqs. 44-45)", 19.0, "Hz",
                      "Chapter 3, eqs. 44-45")
DAMPER_RATIO = ("damping ratio with the device / without it", 214.0, "%", "Chapter 3")

_DAMPER_NOTE = ("MODEL.md: the numbers of eqs. 44-45 (k = 1288 N/m, c = 0.2 N s/m per plane) give zeta near "
                "0.015, not the 0.1170 printed; the rig computes what the equations give")


# --- results.json -------------------------------------------------------------------------------------------------
def damping_entry(point, params_by_run: dict) -> dict:
    """One impulse point's damping estimate beside the linearised model of its parameters."""
    r = point.result or {}
    entry = {'label': point.label, 'preset': point.settings['preset'], 'mu': point.settings.get('mu'),
             'impulse_time_s': point.t_start_s, 'status': r.get('status_text') or (
                 f"touchdown at {point.touchdown['time_s']:.4f} s" if point.touchdown else 'no result')}
    ok = r.get('status') == 0
    for key in ('zeta', 'zeta_uncertainty', 'fn_hz', 'fn_hz_uncertainty', 'fd_hz', 'delta', 'k_n_per_m',
                'c_ns_per_m', 'peaks_used', 'zeta_half_power', 'fn_half_power_hz'):
        entry[key] = r.get(key) if ok else None
    params = {**params_by_run[point.settings['run']], **{k: v for k, v in point.settings.items()
                                                         if k in params_by_run[point.settings['run']]}}
    pivot = 'sliding' if params['mu'] == 0.0 else 'stuck'
    modes = linear.modal(params, 0.0, pivot=pivot).modes
    if ok:
        mode = min(modes, key=lambda m: abs(m.frequency_hz - r['fn_hz']))
        entry['linear'] = {'pivot': pivot, 'fn_hz': mode.frequency_hz, 'zeta': mode.zeta,
                           'zeta_error': r['zeta'] / mode.zeta - 1.0, 'fn_error': r['fn_hz'] / mode.frequency_hz - 1.0,
                           'valid': pivot == 'sliding',
                           'note': 'the linear model with the pivot free to slide, as the dissertation\'s '
                                   'identification k = m wn^2 assumes' if pivot == 'sliding' else
                                   'mu > 0 at rest: the pivot sticks or stick-slips, so the decay is not that of a '
                                   'linear system; compared with the pinned-pivot model for reference'}
    return entry


def results(campaign: dict, runner) -> dict:
    """``damping``: the first case's figures, every case, and the ring-geometry stiffness of the first run."""
    runs = points.params_by_run(runner)
    impulses = points.of_kind(runner, 'impulse')
    cases = [damping_entry(p, runs) for p in impulses]
    main = cases[0]
    damping = {k: main.get(k) for k in ('zeta', 'fn_hz', 'k_n_per_m', 'c_ns_per_m')}
    damping['case'] = main['label']
    damping['cases'] = cases
    geometry = stiffness_from_geometry(runs[impulses[0].settings['run']], compare=False)
    # the dissertation's first item of future work: the stiffness its rings give, beside the identified one
    damping['k_geometry_n_per_m'] = geometry.k_radial_rotor_n_per_m
    damping['k_geometry_note'] = (
        'two bearing units from the ring geometry (rigid, uniform magnetisation at Br); the identified k = m wn^2 '
        'is the translational mode of the whole rotor, which also carries the pivot and the motor magnet')
    return {'damping': damping}


# --- the printed summary ------------------------------------------------------------------------------------------
def summary_rows(results: dict) -> list[tuple[str, str]]:
    """One line per impulse case, and the ring-geometry stiffness."""
    rows = []
    for case in results.get('damping', {}).get('cases', []):
        if case.get('zeta') is None:
            rows.append((f"damping, {case['preset']}, {case['label']}", case['status']))
            continue
        lin = case.get('linear', {})
        rows.append((f"damping, {case['preset']}, {case['label']}",
                     f"zeta {case['zeta']:.4f} (linear {lin.get('pivot')} {lin.get('zeta', float('nan')):.4f}), "
                     f"fn {case['fn_hz']:.2f} Hz (linear {lin.get('fn_hz', float('nan')):.2f}), "
                     f"k {case['k_n_per_m']:.0f} N/m, c {case['c_ns_per_m']:.3f} N s/m"))
    if results.get('damping', {}).get('k_geometry_n_per_m') is not None:
        rows.append(('radial stiffness from the ring geometry', f"{results['damping']['k_geometry_n_per_m']:.0f} N/m "
                     '(two bearing units; the dissertation identifies 1548 N/m)'))
    return rows


# --- the report ---------------------------------------------------------------------------------------------------
def _decay_figures(page, case: dict, label: str, window: dict, tag: str) -> None:
    """The recorded decay of one case with its log-decrement peaks, and its spectrum."""
    accel = page.stream(page.recording_of({**window, **case}), ACCELEROMETER, f"{label} decay")
    if accel is None:
        return
    t0, t1 = float(window["t_start_s"]), float(window["t_end_s"])
    times, channels = accel.window(t0, t1)
    x = channels.get("x")
    if x is None or x.size < 16:
        page.note(f"{label}: the accelerometer holds {0 if x is None else x.size} samples of channel x "
                  f"in the window {t0:.3f}-{t1:.3f} s; no decay figure")
        return
    result = log_decrement(x, accel.sample_rate_hz, mass_kg=page.params.get("m"))
    summary = (f"zeta {result.zeta:.4f}, fn {result.fn_hz:.2f} Hz from {result.peaks_used} peaks"
               if result.ok else f"log decrement: {result.status_text}")
    page.figure(f"{tag}_decay", f"{label}: accelerometer X after the impulse, window {t0:.3f}-{t1:.3f} s "
                f"of simulated time; the peaks used by the log decrement are marked ({summary})",
                lambda p: figures.decay_figure(result, p, title=f"{label}: free decay", t_offset_s=t0))
    freqs, amplitude = figures.amplitude_spectrum(x, accel.sample_rate_hz)
    lin = case.get("linear") or {}
    marks = {"log decrement fn": result.fn_hz if result.ok else None,
             f"linear model fn ({lin.get('pivot', '?')} pivot)": number_or_none(lin.get("fn_hz"))}
    page.figure(f"{tag}_spectrum", f"{label}: amplitude spectrum of the accelerometer X decay",
                lambda p: figures.spectrum_figure(
                    freqs, amplitude, p, title=f"{label}: spectrum of the decay",
                    ylabel="acceleration X amplitude 0-pk [m/s^2] (Hann)", marks=marks, f_max_hz=100.0))


def report(page) -> None:
    """The table of cases, and each case's decay and spectrum in its own window of its own run's recording."""
    damping = page.results.get("damping")
    page.section("Impulse tests: free decay and log decrement", "impulse")
    if not isinstance(damping, dict):
        page.note("results.json has no damping results")
        return
    cases = [c for c in damping.get("cases", []) or [] if isinstance(c, dict)] or [damping]
    headers = ["case", "preset", "mu [-]", "zeta [-]", "fn [Hz]", "fd [Hz]", "delta [-]", "k [N/m]",
               "c [N s/m]", "status", "linear model pivot", "linear fn [Hz]", "linear zeta [-]"]
    rows = []
    for case in cases:
        lin = case.get("linear") or {}
        rows.append([case.get("label", "main"), case.get("preset", page.data.get("preset")), case.get("mu"),
                     case.get("zeta"), case.get("fn_hz"), case.get("fd_hz"), case.get("delta"),
                     case.get("k_n_per_m"), case.get("c_ns_per_m"), case.get("status"), lin.get("pivot"),
                     lin.get("fn_hz"), lin.get("zeta")])
    page.table(headers, rows)
    windows = page.data.get("windows") or []
    for i, case in enumerate(cases):
        label = str(case.get("label", f"case {i + 1}"))
        impulse_s = number_or_none(case.get("impulse_time_s"))
        window = window_of(windows, label, impulse_s, i, ("decay", "impulse"))
        if window is None and impulse_s is not None:
            window = {"t_start_s": impulse_s, "t_end_s": impulse_s + FALLBACK_DECAY_S}
            page.note(f"{label}: no window in results.json; the {FALLBACK_DECAY_S:g} s after the impulse "
                      f"at {impulse_s:.3f} s are shown")
        if window is None:
            page.note(f"{label}: no decay window and no impulse time in results.json; no decay figure")
            continue
        _decay_figures(page, case, label, window, f"impulse_{i + 1}")


# --- reported values ----------------------------------------------------------------------------------------------
def _is_damper(case: dict) -> bool:
    return "damper" in str(case.get("preset", "")) or "damper" in str(case.get("label", ""))


def _base_case(cases: list[dict]) -> dict | None:
    """The impulse case the dissertation's identification is compared with: no damper, pivot free (mu = 0)."""
    plain = [c for c in cases if not _is_damper(c)]
    free = [c for c in plain if number_or_none(c.get("mu")) == 0.0]
    return (free or plain or [None])[0]


def reported_values(results: dict, params: dict) -> list[dict]:
    """fn, zeta and k beside Table 2-1; the damper case beside Chapter 3; the ring-geometry stiffness."""
    damping = results.get("damping") or {}
    cases = [c for c in damping.get("cases", []) or [] if isinstance(c, dict)]
    base = _base_case(cases)
    source = damping if number_or_none(damping.get("zeta")) is not None else (base or {})
    label = f"case {source.get('label')}" if source is not damping and source.get("label") else "main case"
    cond = (f"rig: {label}, log decrement of the accelerometer decay; the dissertation's identification assumes "
            "the pivot free to slide (mu = 0)")
    rows = [row(FN_HZ, source.get("fn_hz"), cond), row(ZETA, source.get("zeta"), cond),
            row(K_N_PER_M, source.get("k_n_per_m"), cond)]
    geometry = damping.get("k_geometry_n_per_m")
    if geometry is not None:
        rows.append(row(K_N_PER_M, geometry, "rig: two bearing units from the ring geometry (equivalent-charge "
                        "model, ideal rigid magnetisation); it differs from the identified value, see the note "
                        "on the stiffness", quantity="radial stiffness from magnet geometry (rotor)"))
    damper = next((c for c in cases if _is_damper(c)), None)
    if damper is None:
        return rows
    lin = damper.get("linear") or {}
    measured = f"rig: case {damper.get('label', '')}, log decrement of the recorded decay"
    computed = f"rig: linearised model ({lin.get('pivot', '?')} pivot) of the damper preset. {_DAMPER_NOTE}"
    base_zeta = number_or_none((base or {}).get("zeta")) or number_or_none(damping.get("zeta"))
    damper_zeta = number_or_none(damper.get("zeta"))
    ratio = 100.0 * damper_zeta / base_zeta if damper_zeta is not None and base_zeta else None
    rows += [row(DAMPER_ZETA_MEASURED, damper_zeta, measured),
             row(DAMPER_ZETA_COMPUTED, lin.get("zeta"), computed),
             row(DAMPER_FN_MEASURED, damper.get("fn_hz"), measured),
             row(DAMPER_FN_COMPUTED, lin.get("fn_hz"), computed),
             row(DAMPER_RATIO, ratio, "rig: measured zeta of the damper case over that of the case without it")]
    return rows
