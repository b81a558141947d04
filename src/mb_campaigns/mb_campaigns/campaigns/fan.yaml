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
  base_vibration: {duration_s: 0.5}
runs:
  - label: rated
    points:
      - {label: "6360 rpm", procedure: runout}
# The housing vibration of Chapter 6 (Tables 6-1, 6-2, Fig. 6-8) on the model alone, each motor the fan_ch6 rotor
# with its preload (the mean axial force of the magnet on the sheet and stator) and its 6X / 12X axial ripple:
base_vibration: {duration_s: 1.0}     # rotor time of each model-alone run, second half evaluated [s]
motors:
  M1P:     # M1 without the magnetic sheet; Fa: assumed, M4P's 3.07 mN (the magnet over the stator core without a
           # sheet; the dissertation does not compute M1P); no ripple assumed (M1's symmetric motor has none)
    sheet: false
    set: {Fa: 0.00307, axial_6x: 0.0, axial_12x: 0.0}
  M1:      # symmetric sheet: Fa 32.11 mN by FEM, a DC term only (Chapter 6, Fig. 6-3)
    sheet: true
    set: {Fa: 0.03211, axial_6x: 0.0, axial_12x: 0.0}
  M4P:     # M4 without the sheet: Fa 3.07 mN, 6X 1.10 mN, 12X 0.10 mN by FEM (Chapter 6; 0-pk assumed)
    sheet: false
    set: {Fa: 0.00307, axial_6x: 0.0011, axial_12x: 0.0001}
  M4:      # asymmetric sheet: Fa 27.95 mN, 6X 1.66 mN, 12X 0.12 mN by FEM (Chapter 6; the fan_ch6 preset)
    sheet: true
    set: {Fa: 0.02795, axial_6x: 0.00166, axial_12x: 0.00012}
