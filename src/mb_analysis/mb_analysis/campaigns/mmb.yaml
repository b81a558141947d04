# Chapter 5: the scaled-down MMB motor at its rated 1850 rpm: radial runout and friction torque loss against speed.
# The dissertation compares it with the micro ball-bearing motor it replaced (Fig. 5-9: lower friction loss,
# 21 % lower radial vibration); the rig has no model of that ball-bearing motor, so the report shows the MMB
# motor's own figures beside the dissertation's "under 1.93e-4 N m" of friction torque loss.
name: mmb
description: MMB motor (Chapter 5) at 1850 rpm, runout and friction torque loss
preset: mmb_ch5
start: steady
defaults:
  settle_s: 1.0
  plateau_s: 1.0
  record_revolutions: 30
quick:
  settle_s: 0.5
  plateau_s: 0.5
  record_revolutions: 10
runs:
  - label: rated
    points:
      - {label: "1850 rpm", procedure: runout}
      - {label: "1500 rpm", procedure: friction, set: {speed_hz: 25.0}}
      - {label: "1850 rpm", procedure: friction, set: {speed_hz: 30.8333333333}}
      - {label: "2200 rpm", procedure: friction, set: {speed_hz: 36.6666666667}}
