# RRO at rated speed with its order spectrum (Fig. 2-12 and 2-14).
name: runout
description: RRO of the yoke bush at the preset's speed, with its spectrum
start: steady          # on the linear steady-state orbit: no start-up transient to wait out
defaults:
  settle_s: 1.0            # what is left of the nonlinear transient decays [s]
  record_revolutions: 60
quick:
  settle_s: 0.5
  record_revolutions: 20
runs:
  - label: rated
    points:
      - {label: "preset speed", procedure: runout}
