# A speed ramp through the first critical speed (1305 rpm in the dissertation): the 1X runout peaks near it.
name: run-up
description: speed ramp through the first critical speed, 1X runout against speed
start: spinning
defaults:
  settle_s: 3.0
  analyzer_settle_s: 0.0
  record_revolutions: 4
quick:
  settle_s: 1.0
runs:
  - label: ramp
    points:
      - {label: "600 to 2400 rpm", procedure: run-up, from_hz: 10.0, to_hz: 40.0, ramp_hz_per_s: 3.0,
         quick: {ramp_hz_per_s: 10.0}}
