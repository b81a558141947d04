# Chapter 6: the mobile fan motor M4 at its rated 6360 rpm, with its axial preload and the 6X / 12X axial force
# harmonics (Tables 6-1, 6-2 report the vibration harmonics; the load cell sees the axial ripple).
name: fan
description: RRO of the fan motor at its rated speed (6360 rpm)
preset: fan_ch6
start: steady          # on the linear steady-state orbit: no start-up transient to wait out
defaults:
  settle_s: 0.5
  record_revolutions: 100
quick:
  settle_s: 0.2
  record_revolutions: 40
runs:
  - label: rated
    points:
      - {label: "6360 rpm", procedure: runout}
