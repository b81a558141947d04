# Chapter 4: radial runout of the MB motor at 3720 rpm (62 Hz) with the bias magnet above the shaft, tuned as a
# vibration absorber to the running speed, and with the magnet removed (no coupling, no pull).  The dissertation
# reports 89 % of the vibration without it (Fig. 4-8); the report shows the rig's ratio of the two RRO values
# (first run with the magnet, second without: the report reads them in this order) and why it is near 100 %.
name: bias-magnet
description: RRO at 62 Hz with the tuned bias magnet and without it
preset: bias_magnet_ch4
start: steady          # on the linear steady-state orbit (magnet included): no start-up transient to wait out
# the radial vibration of the motor base per point and the Fig. 4-5 / 4-6 sweeps, on the model alone: rotor time
# of each run, second half evaluated [s]
base_vibration: {duration_s: 1.0}
defaults:
  settle_s: 1.0
  record_revolutions: 60
quick:
  settle_s: 0.5
  record_revolutions: 20
  base_vibration: {duration_s: 0.5}
runs:
  - label: absorber on
    points:
      - {label: "62 Hz, bias magnet", procedure: runout}
  - label: absorber off
    set: {absorber_mass: 0.0, bias_force: 0.0}
    points:
      - {label: "62 Hz, no bias magnet", procedure: runout}
