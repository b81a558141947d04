# RRO for U = 0.1, 0.2, 0.3 e-5 kg m at 3000 rpm (Fig. 2-15): about proportional to U.
name: unbalance-sweep
description: RRO against mass unbalance at 3000 rpm
start: steady          # on the linear steady-state orbit: no start-up transient to wait out
defaults:
  settle_s: 1.0
  record_revolutions: 60
quick:
  settle_s: 0.5
  record_revolutions: 20
runs:
  - label: unbalances
    set: {speed_hz: 50.0}
    points:
      - {label: "U = 0.1e-5 kg m", procedure: runout, set: {U: 1.0e-6}}
      - {label: "U = 0.2e-5 kg m", procedure: runout, set: {U: 2.0e-6}}
      - {label: "U = 0.3e-5 kg m", procedure: runout, set: {U: 3.0e-6}}
