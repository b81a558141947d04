# Hammer test at rest (Chapter 2, and Chapter 3 with the damping device).
# The dissertation identifies k = m wn^2 from it, which assumes the pivot slides freely (mu = 0, MODEL.md);
# the same test with the pivot's friction (mu of the preset) shows what that identification would miss.
name: impulse
description: hammer test at rest, log-decrement damping (Chapter 2; Chapter 3 on wang2005_damper)
start: rest
defaults:
  pre_s: 0.2          # quiet record before the hit [s]
  record_s: 2.0       # free decay recorded after the hit: > 5 time constants of the slowest decay [s]
  # a hit at the CM height, along X: the cylindrical mode (near 23.8 Hz on wang2005) dominates the response
  hammer: {peak_force_n: 0.5, duration_s: 0.001, z_body_m: 0.0, direction: [1.0, 0.0]}
quick:
  record_s: 1.5
runs:
  - label: wang2005
    preset: wang2005
    set: {speed_hz: 0.0}
    points:
      - {label: "sliding pivot (mu = 0)", procedure: impulse, set: {mu: 0.0}}
      - {label: "pivot friction (mu = 0.01, Table 2-1)", procedure: impulse, set: {mu: 0.01}}
  - label: wang2005_damper
    preset: wang2005_damper
    set: {speed_hz: 0.0}
    points:
      - {label: "damper, sliding pivot (mu = 0)", procedure: impulse, set: {mu: 0.0}}
