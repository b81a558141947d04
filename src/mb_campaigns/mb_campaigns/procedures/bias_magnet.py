"""Chapter 4: radial vibration at 62 Hz with the bias magnet above the shaft and without it.

The magnet is a vibration absorber tuned to the running speed, with its upward pull. Per point, the runout at the
laser target through the graph, and the radial vibration of the motor base as the dissertation measured it (an
accelerometer "attached to the base of the motor in the radial direction", 4.3; :mod:`mb_campaigns.base_vibration`)
with the driving power. The base ratio with / without is set beside the 89 % (Fig. 4-8), the power saved beside
the 0.24 W. Then the Fig. 4-5 procedure on the model alone: the net axial force set through Dz (the dissertation's
-2.981, -4.804, -6.803 N at Dz = 2, 3, 4 e-4 m) without the magnet, the same with the pivot friction off (which
physics decides the trend), and the Fig. 4-6 curves with the magnet's pull varied at each Dz.

The campaign's first run has the magnet, its second not: the ratios are read in that order.
"""

from __future__ import annotations

import numpy as np

from mb_campaigns import base_vibration
from mb_campaigns.procedures import points
from mb_campaigns.report import figures
from mb_campaigns.report.values import number_or_none, row

POINTS = {'runout': points.drive_runout}

#: The dissertation's value: (quantity, value, unit, where it is given).
BIAS_MAGNET_RATIO = ("radial vibration at 62 Hz with the bias magnet / without it", 89.0, "%",
                     "Chapter 4, Fig. 4-8 (0.197 G pk-pk with it)")
BASE_RATIO = ("radial base vibration at 62 Hz with the bias magnet / without it (pk-pk)", 89.0, "%",
              "Chapter 4, Fig. 4-8(a, b): accelerometer on the motor base, radial")
BASE_WITH = ("radial base vibration at 62 Hz with the bias magnet (0.539 N, net -6.735 N)", 197.0, "mG pk-pk",
             "Chapter 4, Fig. 4-8(b): 0.197 G pk-pk")
POWER_SAVED = ("driving power saved by the bias magnet at 62 Hz", 0.24, "W", "Chapter 4, 4.3")
#: Chapter 4, Fig. 4-5: the net axial force without the magnet at each Dz [m] -> [N] (negative: downward).
DZ_NET_FORCE = ((2e-4, -2.981), (3e-4, -4.804), (4e-4, -6.803))
FIG_4_5_TREND = ("Fig. 4-5: radial base vibration from net axial force -2.981 N to -6.803 N (pk-pk change)", None,
                 "%", "Chapter 4, Fig. 4-5: 'the radial vibration is decreased when the net axial force is "
                 "increased' (the values are in the figure, not the text)")
#: The magnet's pull [N] of the Fig. 4-6 curves: assumed points over the range of Fig. 4-4(c) (the text gives
#: only the 0.539 N of the optimum).
FIG_4_6_PULLS = (0.2, 0.539, 1.0)

# Why the rig's ratio is near 100 % (numbers of the bias_magnet_ch4 preset at 62 Hz): the absorber adds at most
# k_ab^2 / (omega c_a) = 51^2 / (390 x 0.295) = 23 N/m at the shaft top against the rotor's dynamic stiffness
# m omega^2 - 2k = 9.2e3 N/m, and the magnet's own axial stiffness (|k_z| <= 110 N/m over the stated gaps)
# would tune the 38 g magnet to 8.6 Hz at most, not 62 Hz.
_BIAS_NOTE = ("rig: 100 RRO with / RRO without (pk-pk at the laser target). In the rig the change comes from the "
              "bias pull lowering the pivot load; the tuned magnet adds under 23 N/m at the shaft top against the "
              "rotor's 9.2e3 N/m dynamic stiffness at 62 Hz, and the magnet's own axial stiffness (at most 110 N/m) "
              "cannot tune it to 62 Hz, so the dissertation's mechanism is not reproduced from its geometry")


def ratio_pct(runout: dict) -> float | None:
    """100 RRO with the magnet / RRO without it: the first two points of ``results.runout``, in that order."""
    found = runout.get("points") or []
    with_magnet, without = ((number_or_none(p.get("rro_um")) for p in found[:2]) if len(found) >= 2
                            else (None, None))
    return 100.0 * with_magnet / without if with_magnet is not None and without else None


def _pull(params: dict, bias_force: float) -> dict:
    """The magnet at another pull: its radial coupling scaled as the preset's point-dipole estimate scales it.

    ``absorber_coupling = 2 F / D`` with ``F ~ D^-4`` (bias_magnet_ch4): at the pull ``F`` the coupling is the
    preset's times ``(F / F_0)^(5/4)``; the mount (the xy table) and the magnet's mass stay.
    """
    scale = (bias_force / params['bias_force']) ** 1.25
    return {**params, 'bias_force': bias_force, 'absorber_coupling': params['absorber_coupling'] * scale}


def _radial(found: dict) -> dict:
    r = found['radial']
    return {'radial_pkpk_mg': r['pkpk_mg'], 'radial_1x_0pk_mg': r['1x_0pk_mg'],
            'drive_power_w': found['drive_power_w'], 'pivot_load_n': found['pivot_load_n']}


def axial_force_sweep(campaign: dict, runner, with_magnet: dict) -> dict:
    """Fig. 4-5 (no magnet, net axial force through Dz; also with mu = 0) and Fig. 4-6 (the pull varied)."""
    settings = runner.settings_block('base_vibration')
    duration = float(settings.get('duration_s', 1.0))
    off = {**with_magnet, 'absorber_mass': 0.0, 'bias_force': 0.0}
    fig_4_5, fig_4_6 = [], []
    for dz, net in DZ_NET_FORCE:
        # the rig's Fa is the net axial force without the magnet (bias_magnet_ch4: the load cell's value taken
        # as excluding the rotor weight); k stays (Dz sets the preload here, as in the dissertation's Fig. 4-5)
        no_magnet = {**off, 'Fa': -net, 'Dz': dz}
        point = {'Dz_m': dz, 'net_axial_force_n': net,
                 **_radial(base_vibration.measure(no_magnet, duration_s=duration))}
        point['friction_off'] = _radial(base_vibration.measure({**no_magnet, 'mu': 0.0}, duration_s=duration))
        fig_4_5.append(point)
        curve = [{'bias_force_n': 0.0, 'net_axial_force_n': net, 'magnet': False,
                  **{k: point[k] for k in ('radial_pkpk_mg', 'radial_1x_0pk_mg', 'drive_power_w')}}]
        for pull in settings.get('pulls_n', FIG_4_6_PULLS):
            magnet = _pull({**with_magnet, 'Fa': -net, 'Dz': dz}, float(pull))
            curve.append({'bias_force_n': float(pull), 'net_axial_force_n': net + float(pull), 'magnet': True,
                          'absorber_coupling_n_per_m': magnet['absorber_coupling'],
                          **_radial(base_vibration.measure(magnet, duration_s=duration))})
        fig_4_6.append({'Dz_m': dz, 'points': curve})
    forces = np.array([-p['net_axial_force_n'] for p in fig_4_5])
    change = {kind: 100.0 * (fig_4_5[-1][key] / fig_4_5[0][key] - 1.0) if fig_4_5[0][key] else None
              for kind, key in (('pkpk', 'radial_pkpk_mg'), ('1x', 'radial_1x_0pk_mg'))}
    off_change = 100.0 * (fig_4_5[-1]['friction_off']['radial_pkpk_mg']
                          / fig_4_5[0]['friction_off']['radial_pkpk_mg'] - 1.0)
    slope = float(np.polyfit(forces, [p['radial_pkpk_mg'] for p in fig_4_5], 1)[0])
    return {'fig_4_5': fig_4_5, 'fig_4_6': fig_4_6,
            'trend': {'change_pct': change, 'friction_off_change_pct': off_change,
                      'slope_mg_per_n': slope, 'rig': 'rises' if slope > 0 else 'falls',
                      'dissertation': 'falls',
                      'kind': 'radial base vibration pk-pk from the smallest to the largest |net axial force| '
                              'without the magnet; slope of pk-pk against |net axial force| [mG/N]; '
                              'friction_off: the same with mu = 0'}}


def results(campaign: dict, runner) -> dict:
    """``runout`` (both points, each with its ``base_vibration``) and ``bias_magnet``: ratios, power, Figs. 4-5/4-6."""
    runout = points.runout_results(runner)
    duration = float(runner.settings_block('base_vibration').get('duration_s', 1.0))
    entries = runout.get('points') or [runout]
    found = [p for p in runner.points if p.procedure == 'runout']
    for entry, point in zip(entries, found):
        entry['base_vibration'] = base_vibration.measure(points.point_params(runner, point), duration_s=duration)
    out = {'ratio_pct': ratio_pct(runout), 'dissertation_ratio_pct': BIAS_MAGNET_RATIO[1],
           'ratio_kind': '100 RRO with the magnet / RRO without it, pk-pk at the laser target'}
    if len(entries) >= 2 and all('base_vibration' in e for e in entries[:2]):
        with_, without = (e['base_vibration'] for e in entries[:2])
        out['base'] = {
            'ratio_pkpk_pct': 100.0 * with_['radial']['pkpk_mg'] / without['radial']['pkpk_mg'],
            'ratio_1x_pct': 100.0 * with_['radial']['1x_0pk_mg'] / without['radial']['1x_0pk_mg'],
            'with_pkpk_mg': with_['radial']['pkpk_mg'], 'without_pkpk_mg': without['radial']['pkpk_mg'],
            'with_1x_0pk_mg': with_['radial']['1x_0pk_mg'], 'without_1x_0pk_mg': without['radial']['1x_0pk_mg'],
            'drive_power_with_w': with_['drive_power_w'], 'drive_power_without_w': without['drive_power_w'],
            'power_saved_w': without['drive_power_w'] - with_['drive_power_w'],
            'dissertation': {'ratio_pct': BASE_RATIO[1], 'with_pkpk_mg': BASE_WITH[1],
                             'power_saved_w': POWER_SAVED[1]},
            'kind': '100 with / without of the radial base vibration (accelerometer on the base, X), pk-pk and '
                    '1X 0-pk; drive power = mean drive torque x spin rate'}
        sessions = points.params_by_run(runner)
        with_magnet = sessions[found[0].settings['run']]
        if with_magnet['absorber_mass'] > 0.0 and with_magnet['bias_force'] > 0.0:
            out.update(axial_force_sweep(campaign, runner, with_magnet))
    return {'runout': runout, 'bias_magnet': out}


def summary_rows(results: dict) -> list[tuple[str, str]]:
    """Both runout points, the RRO ratio, each point's base vibration, the base ratio, power and Fig. 4-5 trend."""
    rows = points.runout_summary(results)
    bm = results.get('bias_magnet') or {}
    ratio = bm.get('ratio_pct')
    if ratio is not None:
        rows.append(('RRO with / without the bias magnet', f'{ratio:.1f} % (dissertation {BIAS_MAGNET_RATIO[1]:g} %)'))
    ro = results.get('runout') or {}
    for p in ro.get('points', [ro]):
        b = p.get('base_vibration')
        if b:
            rows.append((f"base vibration {p.get('label', '')} (M {b['base_mass_kg']:g} kg)",
                         f"radial {b['radial']['pkpk_mg']:.3f} mG pk-pk, 1X {b['radial']['1x_0pk_mg']:.3f} mG 0-pk; "
                         f"drive power {b['drive_power_w'] * 1e3:.3f} mW"))
    base = bm.get('base')
    if base:
        rows.append(('base vibration with / without the bias magnet',
                     f"pk-pk {base['ratio_pkpk_pct']:.1f} %, 1X {base['ratio_1x_pct']:.1f} % (dissertation "
                     f"{BASE_RATIO[1]:g} % pk-pk; with it {BASE_WITH[1]:g} mG pk-pk)"))
        rows.append(('driving power saved by the bias magnet',
                     f"{base['power_saved_w'] * 1e3:.3f} mW (dissertation {POWER_SAVED[1]:g} W)"))
    for p in bm.get('fig_4_5', []):
        rows.append((f"Fig. 4-5 Dz {p['Dz_m'] * 1e4:g}e-4 m, net axial force {p['net_axial_force_n']:g} N",
                     f"radial {p['radial_pkpk_mg']:.3f} mG pk-pk, 1X {p['radial_1x_0pk_mg']:.3f} mG 0-pk; mu = 0: "
                     f"{p['friction_off']['radial_pkpk_mg']:.3f} mG pk-pk"))
    trend = bm.get('trend')
    if trend:
        forces = [abs(force) for _, force in DZ_NET_FORCE]
        rows.append((f'Fig. 4-5 trend, |net axial force| {forces[0]:g} -> {forces[-1]:g} N',
                     f"radial pk-pk {trend['change_pct']['pkpk']:+.1f} % ({trend['rig']}); with mu = 0 "
                     f"{trend['friction_off_change_pct']:+.2f} %; dissertation: {trend['dissertation']}"))
    for curve in bm.get('fig_4_6', []):
        rows.append((f"Fig. 4-6 Dz {curve['Dz_m'] * 1e4:g}e-4 m: pull [N] -> radial [mG pk-pk]", ', '.join(
            f"{p['bias_force_n']:g} {p['radial_pkpk_mg']:.3f}" for p in curve['points'])))
    return rows


def report(page) -> None:
    """Both points, their ratio beside the 89 %, their orbits and orders side by side, each point's figures."""
    page.section("Bias magnet (Chapter 4): runout with and without the magnet", "bias-magnet")
    found = points.runout_points_of(page)
    points.runout_table(page, found)
    runout = page.results.get("runout") if isinstance(page.results.get("runout"), dict) else {}
    page.table(["quantity", "rig", "dissertation", "unit"],
               [["RRO with the magnet / without it", ratio_pct(runout), BIAS_MAGNET_RATIO[1], "%"]])
    page.text(_BIAS_NOTE)
    analysed = points.runout_point_figures(page, found, "runout")
    if len(analysed) >= 2:
        harmonics = {points.point_label(p): p.get("harmonics_um") or {} for p in found}
        page.figure("bias_magnet_runout", "laser-target orbits at 62 Hz with the bias magnet and without it, each "
                    "over its own whole revolutions, and their 1X-3X radial amplitudes (0-pk, runout_analyzer)",
                    lambda p: figures.runout_comparison_figure(analysed, harmonics, p,
                                                               title="runout with and without the bias magnet"))
    else:
        page.note("fewer than two runout points analysed; no with / without figure")
    _base_section(page)


_BASE_NOTE = ("rig: accelerometer on the motor base (radial X, bearing and pivot forces over the assumed base mass). "
              "The magnet lowers the pivot load by its pull, and with it the pivot's lateral Coulomb friction "
              "mu N, which carries part of the rotor's force to the base; the tuned magnet's own coupling is too "
              "weak to absorb (see the runout note)")
_TREND_NOTE = ("rig: the only path from the net axial force to the radial motion in the model is the pivot load N "
               "and its lateral friction mu N (the penalty contact's stiffness does not depend on N): more force, "
               "more friction on the pivot, more force on the base; with mu = 0 the base vibration does not change "
               "(friction_off). The dissertation's fall would need a physics the rig lacks, e.g. an axial "
               "stiffness or damping of the bearing rings that grows with Dz")


def _base_section(page) -> None:
    page.section("Bias magnet: vibration of the motor base (Figs. 4-5 to 4-8)", "bias-magnet-base")
    bm = page.results.get("bias_magnet") or {}
    base = bm.get("base") or {}
    if not base:
        page.note("results.json has no base vibration")
        return
    page.table(["quantity", "rig", "dissertation", "unit"], [
        ["radial base vibration with the magnet", base.get("with_pkpk_mg"), BASE_WITH[1], "mG pk-pk"],
        ["radial base vibration without it", base.get("without_pkpk_mg"), None, "mG pk-pk"],
        ["with / without, pk-pk", base.get("ratio_pkpk_pct"), BASE_RATIO[1], "%"],
        ["with / without, 1X 0-pk", base.get("ratio_1x_pct"), None, "%"],
        ["driving power with / without the magnet", f"{base.get('drive_power_with_w', 0) * 1e3:.3f} / "
         f"{base.get('drive_power_without_w', 0) * 1e3:.3f} mW", None, ""],
        ["driving power saved", base.get("power_saved_w"), POWER_SAVED[1], "W"]], name="bias_magnet_base")
    page.text(_BASE_NOTE + ". Power: the rig's saving is the pivot spin friction (2/3) mu a_c omega times the "
              "pull; the dissertation's 0.24 W is electrical power (motor and driver losses the rig does not model).")
    rows = [[p["Dz_m"], p["net_axial_force_n"], p["radial_pkpk_mg"], p["radial_1x_0pk_mg"],
             p["friction_off"]["radial_pkpk_mg"], p["drive_power_w"]] for p in bm.get("fig_4_5", [])]
    page.table(["Dz [m]", "net axial force [N]", "radial [mG pk-pk]", "radial 1X [mG 0-pk]",
                "mu = 0: radial [mG pk-pk]", "drive power [W]"], rows, name="fig_4_5")
    trend = bm.get("trend") or {}
    page.text(f"Fig. 4-5 trend: the rig's radial base vibration {trend.get('rig')} with the net axial force "
              f"(the dissertation's falls). " + _TREND_NOTE)
    rows = [[c["Dz_m"], p["bias_force_n"], p["net_axial_force_n"], p["radial_pkpk_mg"], p["radial_1x_0pk_mg"]]
            for c in bm.get("fig_4_6", []) for p in c["points"]]
    page.table(["Dz [m]", "magnet pull [N]", "net axial force [N]", "radial [mG pk-pk]", "radial 1X [mG 0-pk]"],
               rows, name="fig_4_6")


def reported_values(results: dict, params: dict) -> list[dict]:
    """The RRO ratio, the base ratio beside the 89 %, the base pk-pk, the power saved and the Fig. 4-5 trend."""
    bm = results.get("bias_magnet") or {}
    base, trend = bm.get("base") or {}, bm.get("trend") or {}
    return [row(BIAS_MAGNET_RATIO, ratio_pct(results.get("runout") or {}), _BIAS_NOTE),
            row(BASE_RATIO, base.get("ratio_pkpk_pct"), _BASE_NOTE),
            row(BASE_WITH, base.get("with_pkpk_mg"), "rig: the absolute value scales with 1 / base_mass (assumed)"),
            row(POWER_SAVED, base.get("power_saved_w"), "rig: pivot spin friction only; the dissertation's is "
                "electrical"),
            row(FIG_4_5_TREND, (trend.get("change_pct") or {}).get("pkpk"), _TREND_NOTE)]
