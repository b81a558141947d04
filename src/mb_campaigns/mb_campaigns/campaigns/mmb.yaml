# Chapter 5: the scaled-down MMB motor beside the micro ball-bearing (MBB) motor it was made from, both at their
# rated 1850 rpm: radial runout, friction torque loss against speed (the friction_analyzer on the torque meter,
# through the graph) and the radial vibration of the housing on a free table (Fig. 5-10: the dissertation's
# accelerometer on the motor).  The housing vibration is the force both bearing planes and the pivot put on the
# stator over an assumed housing + table mass (mb_sim.housing), computed for each run's parameters by the
# model alone: the accelerometer node's 'base' location holds the bearing and pivot forces, not the magnetic reaction.
# The report shows the rig's "MMB vs MBB, % lower" beside the dissertation's 21 % and the friction beside its
# "under 1.93e-4 N m"; the rig's numbers come from physics and catalogue data, not from those figures.
name: mmb
description: MMB motor (Chapter 5) beside the micro ball-bearing motor at 1850 rpm, runout, friction torque loss
  and housing vibration
preset: mmb_ch5
start: steady
housing_vibration: {duration_s: 1.0}   # rotor time of the model-alone run, last half evaluated [s]
defaults:
  settle_s: 1.0
  plateau_s: 1.0
  record_revolutions: 30
quick:
  settle_s: 0.3
  plateau_s: 0.5
  record_revolutions: 10
  housing_vibration: {duration_s: 0.4}
runs:
  - label: MMB
    preset: mmb_ch5
    points:
      - {label: "MMB 1850 rpm", procedure: runout}
      - {label: "MMB 1500 rpm", procedure: friction, set: {speed_hz: 25.0}}
      - {label: "MMB 1850 rpm", procedure: friction, set: {speed_hz: 30.8333333333}}
      - {label: "MMB 2200 rpm", procedure: friction, set: {speed_hz: 36.6666666667}}
  - label: MBB
    preset: mbb_ch5
    points:
      - {label: "MBB 1850 rpm", procedure: runout}
      - {label: "MBB 1500 rpm", procedure: friction, set: {speed_hz: 25.0}}
      - {label: "MBB 1850 rpm", procedure: friction, set: {speed_hz: 30.8333333333}}
      - {label: "MBB 2200 rpm", procedure: friction, set: {speed_hz: 36.6666666667}}
