# Friction torque loss from 3000 to 6000 rpm (Fig. 2-16), measured as the drive torque that holds each speed,
# beside the ball-bearing motor's reference.
name: friction
description: friction torque against speed, 3000 to 6000 rpm, beside the ball-bearing motor
start: steady          # on the linear steady-state orbit: no start-up transient to wait out
defaults:
  settle_s: 1.0
  plateau_s: 1.0
quick:
  settle_s: 1.0
  plateau_s: 0.5
runs:
  - label: speeds
    points:
      - {label: "3000 rpm", procedure: friction, set: {speed_hz: 50.0}}
      - {label: "4000 rpm", procedure: friction, set: {speed_hz: 66.6666666667}}
      - {label: "5000 rpm", procedure: friction, set: {speed_hz: 83.3333333333}}
      - {label: "6000 rpm", procedure: friction, set: {speed_hz: 100.0}}
