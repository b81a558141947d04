# Chapter 2: the 2X and 3X runout that the dissertation measured (Fig. 2-12) and put down to the unbalanced
# magnetic force of its 4:4 slot/pole motor, which its own model leaves out.  The rig's model has it (off by
# default, mb_sim.elements.magnetic_force); this campaign turns it on.  The dissertation gives no force value: the
# amplitudes below are assumed, about a third of the 1X unbalance force U Omega^2 = 0.144 N at 60.5 Hz, acting at
# the CM plane, so that the 2X and 3X lines stand well above the laser's resolution.
name: umf-4x4
description: RRO spectrum with the 2X / 3X unbalanced magnetic force of the 4:4 motor (assumed amplitudes)
start: steady          # on the linear steady-state orbit (1X, 2X and 3X responses in place)
defaults:
  settle_s: 1.0
  record_revolutions: 60
quick:
  settle_s: 0.5
  record_revolutions: 20
runs:
  - label: with UMF
    set: {umf_2x: 0.05, umf_3x: 0.05, umf_2x_phase: 0.0, umf_3x_phase: 0.0, l_umf: 0.0}
    points:
      - {label: "preset speed, 2X and 3X magnetic force", procedure: runout}
