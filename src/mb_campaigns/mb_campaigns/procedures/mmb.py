"""Chapter 5: the scaled-down MMB motor beside the micro ball-bearing (MBB) motor it was made from, at 1850 rpm.

Per run (motor): radial runout and friction torque loss through the graph, and the radial vibration of the
housing on a free table from the model alone (mb_sim.housing: the force both bearing planes and the pivot
put on the stator over an assumed housing + table mass), beside the dissertation's Fig. 5-9 and 5-10.
"""

from __future__ import annotations

import math

from mb_campaigns.procedures import points
from mb_campaigns.report import figures
from mb_campaigns.report.values import number_or_none, row
from mb_sim.elements.motor import friction_torque
from mb_sim.housing import housing_vibration
from mb_sim.params import pivot_load

POINTS = {'runout': points.drive_runout, 'friction': points.drive_friction}

#: The dissertation's values: (quantity, value, unit, where it is given).
VIBRATION_LOWER = ("radial vibration of the MMB motor below the MBB motor's (pk-pk, housing on a free table, "
                   "1850 rpm)", 21.0, "%", "Chapter 5, Fig. 5-10 (5.954 and 4.668 mG pk-pk)")
MBB_VIBRATION = ("radial vibration of the MBB motor (housing, 1850 rpm)", 5.954, "mG pk-pk", "Chapter 5, Fig. 5-10")
MMB_VIBRATION = ("radial vibration of the MMB motor (housing, 1850 rpm)", 4.668, "mG pk-pk", "Chapter 5, Fig. 5-10")
MMB_FRICTION_MAX = ("friction torque loss of the MMB motor (dissertation: under this value)", 1.93e-4, "N m",
                    "Chapter 5 (peak at Z_gap 0.3 mm), Fig. 5-9")
MBB_FRICTION_1850 = ("friction torque loss of the MBB motor at 1850 rpm (dissertation: above the MMB's)", 1.93e-4,
                     "N m", "Chapter 5, Fig. 5-9: the MBB motor higher than the MMB motor")

#: Chapter 5 radial vibration (pk-pk) of the two motors on a free table [mG] (Fig. 5-10), by run label.
CH5_VIBRATION_MG = {"MBB": MBB_VIBRATION[1], "MMB": MMB_VIBRATION[1]}


# --- results.json -------------------------------------------------------------------------------------------------
def motor_comparison(campaign: dict, runner) -> dict:
    """Per run (motor): housing vibration, RRO, friction; and the MMB-vs-MBB percentages.

    The housing vibration comes from the model alone (mb_sim.housing), RRO and friction through the graph,
    with the Palmgren / pivot model loss at each friction speed beside them.
    """
    settings = runner.settings_block('housing_vibration')
    motors = {}
    for session in runner.sessions:
        label, params = session['label'], session['params']
        run_points = [p for p in runner.points if p.settings.get('run') == label]
        housing = housing_vibration(params, duration_s=float(settings.get('duration_s', 1.0))).to_dict()
        runout = next((points.runout_entry(p.result) for p in run_points if p.procedure == 'runout' and p.result),
                      None)
        friction = [p for p in run_points if p.procedure == 'friction']
        curve = (friction[-1].result or {}) if friction else {}
        speeds = curve.get('speeds_rpm', [])
        model = [friction_torque(params, 2.0 * math.pi * rpm / 60.0, pivot_load(params)) for rpm in speeds]
        motors[label] = {
            'preset': session['preset'], 'housing_vibration': housing,
            'rro_um': runout and runout['rro_um'], 'harmonics_um': runout and runout['harmonics_um'],
            'friction': {'speeds_rpm': speeds, 'torques_nm': curve.get('torques_nm', []),
                         'model_torque_nm': model,
                         'model': 'spin loss of the model: (2/3) mu N a_c + rolling_torque + b_v wz (the MBB\'s '
                                  'rolling_torque and b_v from Palmgren, mb_sim.design.ball_bearing)'},
            'dissertation_vibration_pkpk_mg': CH5_VIBRATION_MG.get(label)}
    out = {'motors': motors, 'dissertation_lower_pct': VIBRATION_LOWER[1],
           'dissertation_note': 'Fig. 5-10: MBB 5.954 mG, MMB 4.668 mG pk-pk (21.6 %; the text says 21 %)'}
    if {'MMB', 'MBB'} <= set(motors):
        mmb, mbb = motors['MMB']['housing_vibration'], motors['MBB']['housing_vibration']
        out['lower_pct'] = {kind: 100.0 * (1.0 - mmb[key] / mbb[key]) for kind, key in
                            (('pkpk', 'pkpk_m_s2'), ('zero_pk_1x', 'zero_pk_1x_m_s2'), ('rms', 'rms_m_s2'))}
        out['lower_pct_note'] = ('MMB vs MBB housing vibration, % lower = 100 (1 - MMB / MBB); negative: the MMB '
                                 'motor vibrates more')
        rated = [(s, t) for m in ('MMB', 'MBB') for s, t in
                 zip(motors[m]['friction']['speeds_rpm'], motors[m]['friction']['torques_nm'])
                 if abs(s - 1850.0) < 5.0]
        if len(rated) == 2:
            out['friction_1850_nm'] = {'MMB': rated[0][1], 'MBB': rated[1][1]}
    return out


def results(campaign: dict, runner) -> dict:
    """``runout`` (every motor's point), ``friction`` (the first motor's curve) and ``motors``."""
    return {'runout': points.runout_results(runner), 'friction': points.friction_results(runner),
            'motors': motor_comparison(campaign, runner)}


# --- the printed summary ------------------------------------------------------------------------------------------
def summary_rows(results: dict) -> list[tuple[str, str]]:
    """Runout and friction lines, then each motor's housing vibration and friction, and the % lower."""
    rows = points.runout_summary(results) + points.friction_summary(results)
    mo = results.get('motors')
    if not mo:
        return rows
    for label, motor in mo['motors'].items():
        h = motor['housing_vibration']
        rows.append((f'housing vibration {label} ({h["speed_rpm"]:.0f} rpm, M {h["housing_mass_kg"]:g} kg)',
                     f'{h["pkpk_mg"]:.4f} mG pk-pk, {h["zero_pk_1x_mg"]:.4f} mG 1X 0-pk, {h["rms_mg"]:.4f} mG RMS'
                     + (f' (dissertation {motor["dissertation_vibration_pkpk_mg"]} mG pk-pk)'
                        if motor.get('dissertation_vibration_pkpk_mg') else '')))
        f = motor['friction']
        rows.append((f'friction torque loss {label} [N m]', ', '.join(
            f'{s:.0f} rpm {t:.3e} (model {m:.3e})' for s, t, m in
            zip(f['speeds_rpm'], f['torques_nm'], f['model_torque_nm']))))
    if mo.get('lower_pct'):
        lp = mo['lower_pct']
        rows.append(('MMB vs MBB vibration, % lower', f"pk-pk {lp['pkpk']:.1f} %, 1X {lp['zero_pk_1x']:.1f} %, "
                     f"RMS {lp['rms']:.1f} % (dissertation {mo['dissertation_lower_pct']:g} % pk-pk)"))
    return rows


# --- the report ---------------------------------------------------------------------------------------------------
def _motor_section(page) -> None:
    page.section("MMB motor beside the micro ball-bearing motor (Chapter 5)", "mmb")
    comparison = page.results.get("motors")
    if not isinstance(comparison, dict) or not comparison.get("motors"):
        page.note("results.json has no motor comparison")
        return
    motors = comparison["motors"]
    rows = []
    for label, motor in motors.items():
        h = motor.get("housing_vibration") or {}
        rows.append([label, motor.get("preset"), h.get("pkpk_mg"), h.get("zero_pk_1x_mg"), h.get("rms_mg"),
                     motor.get("dissertation_vibration_pkpk_mg"), h.get("force_1x_0pk_n"), motor.get("rro_um")])
    page.table(["motor", "preset", "housing pk-pk [mG]", "housing 1X 0-pk [mG]", "housing RMS [mG]",
                "dissertation pk-pk [mG]", "force on the stator 1X 0-pk [N]", "RRO pk-pk [um]"], rows)
    lower = comparison.get("lower_pct") or {}
    page.table(["MMB vs MBB, % lower", "rig", "dissertation"], [
        ["pk-pk", lower.get("pkpk"), comparison.get("dissertation_lower_pct")],
        ["1X 0-pk", lower.get("zero_pk_1x"), None], ["RMS", lower.get("rms"), None]])
    page.text("Housing vibration: the force the bearing planes and the pivot put on the stator, F_unbalance - "
              "m a_cm, over the assumed housing + table mass (mb_sim.housing). Both motors carry the same "
              "unbalance and run below their first critical speed, so both pass on about U wz^2: the rig does "
              "not show the dissertation's 21 % lower vibration of the MMB motor (a source the rig does not "
              "model, such as ball-bearing waviness or ball-pass excitation, or a different unbalance of the "
              "rebuilt rotor, would be needed).")
    friction_rows = []
    for label, motor in motors.items():
        f = motor.get("friction") or {}
        for speed, torque, model in zip(f.get("speeds_rpm", []), f.get("torques_nm", []), f.get("model_torque_nm", [])):
            friction_rows.append([label, speed, torque, model])
    page.table(["motor", "speed [rpm]", "friction torque loss, torque meter [N m]", "model [N m]"], friction_rows)
    page.figure("motors", "friction torque loss against speed of both motors (rig points through the torque "
                "meter, model lines; dashed: the dissertation's 'under 1.93e-4 N m' for the MMB motor) and their "
                "housing vibration beside the dissertation's pk-pk (Fig. 5-10)",
                lambda p: figures.motor_comparison_figure(motors, p, title="MMB and MBB motors at 1850 rpm",
                                                          friction_limit_nm=MMB_FRICTION_MAX[1],
                                                          reported_pkpk_mg=CH5_VIBRATION_MG))


def report(page) -> None:
    """Runout of both motors (with their orbits side by side), the motor comparison and the friction curve."""
    analysed = points.runout_section(page)
    harmonics = {points.point_label(p): p.get("harmonics_um") or {} for p in points.runout_points_of(page)}
    if len(analysed) >= 2:
        page.figure("mmb_runout", "laser-target orbits of the MMB and MBB motors at 1850 rpm, each over its own "
                    "whole revolutions (the laser resolves 0.5 um), and their 1X-3X radial amplitudes (0-pk, "
                    "runout_analyzer)",
                    lambda p: figures.runout_comparison_figure(analysed, harmonics, p,
                                                               title="MMB beside MBB: runout at the laser target"))
    _motor_section(page)


def reported_values(results: dict, params: dict) -> list[dict]:
    """The % lower, each motor's housing vibration and the friction at 1850 rpm beside Chapter 5."""
    comparison = results.get("motors") or {}
    motors = comparison.get("motors") or {}
    lower = comparison.get("lower_pct") or {}
    note = ("rig: 100 (1 - MMB / MBB) of the housing acceleration pk-pk (force on the stator over the assumed "
            "housing + table mass); 1X 0-pk {:.3g} %, RMS {:.3g} %; the unbalance U wz^2 is the same in both "
            "motors and both run below their first critical speed, so the rig's motors transmit about the same "
            "force: it does not reproduce the measured difference").format(
        number_or_none(lower.get("zero_pk_1x")) or float("nan"), number_or_none(lower.get("rms")) or float("nan"))
    rows = [row(VIBRATION_LOWER, lower.get("pkpk"), note)]
    for label, reference in (("MBB", MBB_VIBRATION), ("MMB", MMB_VIBRATION)):
        housing = (motors.get(label) or {}).get("housing_vibration") or {}
        rows.append(row(reference, housing.get("pkpk_mg"),
                        f"rig: housing + table mass {housing.get('housing_mass_kg')} kg assumed (the absolute "
                        "value scales with 1 / mass; the dissertation does not weigh its table)"))
    rated = comparison.get("friction_1850_nm") or {}
    rows.append(row(MMB_FRICTION_MAX, rated.get("MMB"),
                    "rig: MMB motor at 1850 rpm through the torque meter (pivot (2/3) mu N a_c; the magnetic "
                    "coupling drag of the dissertation's dragging torque is not modelled)"))
    mbb_note = ("rig: MBB motor at 1850 rpm, Palmgren M0 + M1 of two assumed 681 bearings (no seal or shield "
                "drag)")
    if rated.get("MMB") is not None and rated.get("MBB") is not None:
        mbb_note += f"; rig MBB / MMB = {rated['MBB'] / rated['MMB']:.3g} (the dissertation finds it above 1)"
    rows.append(row(MBB_FRICTION_1850, rated.get("MBB"), mbb_note))
    return rows
