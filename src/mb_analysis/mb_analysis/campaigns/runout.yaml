# RRO at rated speed with its order spectrum (Fig. 2-12 and 2-14).
name: runout
description: RRO of the yoke bush at the preset's speed, with its spectrum
start: spinning
defaults:
  settle_s: 6.0            # the free whirl excited by the centred start decays [s]
  record_revolutions: 60
quick:
  settle_s: 2.0
  record_revolutions: 20
runs:
  - label: rated
    points:
      - {label: "preset speed", procedure: runout}
