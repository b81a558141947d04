# RRO at 3000, 4500 and 6000 rpm (Fig. 2-13): it falls with speed (gyroscopic effect).
name: speed-sweep
description: RRO against speed at 3000, 4500, 6000 rpm
start: steady          # on the linear steady-state orbit: no start-up transient to wait out
defaults:
  settle_s: 1.0
  record_revolutions: 60
quick:
  settle_s: 0.5
  record_revolutions: 20
runs:
  - label: speeds
    points:
      - {label: "3000 rpm", procedure: runout, set: {speed_hz: 50.0}}
      - {label: "4500 rpm", procedure: runout, set: {speed_hz: 75.0}}
      - {label: "6000 rpm", procedure: runout, set: {speed_hz: 100.0}}
