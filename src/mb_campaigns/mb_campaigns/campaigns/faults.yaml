# Faults on the healthy rig, one at a time, and whether the vibration monitor (mb_analysis vibration_monitor, on
# the base accelerometer and the tachometer) catches each: mechanical ones by the vibration figures (ISO 20816-1
# zone, 1X vector against its acceptance region, bands), instrument ones by the sensor-health checks (a gain change
# of one channel by the axis balance). Each point is a healthy stretch (its alarms are false alarms, after grace_s
# for the previous fault's transient) and then the fault for fault_s; the fault ends by itself (the parameters and
# the instrument go back to healthy).
name: faults
description: each fault injected in turn on the healthy preset; caught or not by the vibration monitor, latency,
  false alarms on the healthy stretches
start: steady
defaults:
  learn_s: 3.0      # healthy run while the monitor learns its baseline [s]
  healthy_s: 3.0    # healthy stretch before each fault [s]
  grace_s: 1.0      # start of a healthy stretch not counted (the previous fault's transient, one window) [s]
  fault_s: 3.0      # how long each fault lasts [s]
  monitor: {window_s: 0.5, baseline_windows: 4}
# the accelerometer's settings (ROS parameters): on the base, the base bolted to the bench through a mount that can
# loosen (stator_loosening), 1.25e5 N/m and 25 N s/m per axis with the 0.5 kg base: a mount resonance at 79.6 Hz,
# zeta 0.05, 32 % above the 60.5 Hz running speed (assumed: a stiff bolted mount, clear of the running speed and of
# the 50 Hz mains harmonics; the base's 1X is then 1.35 times the free base's). Loosened by 30 % it comes down to
# 66.6 Hz, 10 % from the running speed.
accelerometer: {location: base, mount_stiffness: 1.25e+5, mount_damping: 25.0}
quick:
  learn_s: 2.0
  healthy_s: 1.0
  grace_s: 0.5
  fault_s: 1.0
runs:
  - label: healthy
    points:
      - {label: "baseline", procedure: learn}
      - {label: "unbalance step", procedure: fault, expect: vibration,
         fault: {target: rotor_sim, kind: unbalance, magnitude: 1.0e-6, options: {phase: 1.57}}}
      - {label: "unbalance growth", procedure: fault, expect: vibration,
         fault: {target: rotor_sim, kind: unbalance, magnitude: 1.5e-6, ramp_s: 1.0, options: {phase: -2.0}}}
      - {label: "pivot wear", procedure: fault, expect: vibration,
         fault: {target: rotor_sim, kind: pivot_wear, magnitude: 1.0, options: {r_f_per_m: 1.0e-3}}}
      - {label: "bearing stiffness loss", procedure: fault, expect: vibration,
         fault: {target: rotor_sim, kind: stiffness_loss, magnitude: 0.3}}
      - {label: "stiffness loss in one plane", procedure: fault, expect: vibration,
         fault: {target: rotor_sim, kind: stiffness_asymmetry, magnitude: 0.3, options: {plane: lower}}}
      # the touchdown ring closes to 14 um all round (from the 0.5 mm clearance): both planes rub and whirl on
      - {label: "rub at the touchdown ring", procedure: fault, expect: vibration,
         fault: {target: rotor_sim, kind: rub, magnitude: 4.86e-4}}
      - {label: "stator loosening", procedure: fault, expect: vibration,
         fault: {target: accelerometer, kind: stator_loosening, magnitude: 0.3, ramp_s: 0.5}}
      - {label: "accelerometer dropout", procedure: fault, expect: sensor,
         fault: {target: accelerometer, kind: dropout, duration_s: 0.2}}
      - {label: "accelerometer stuck", procedure: fault, expect: sensor,
         fault: {target: accelerometer, kind: stuck, options: {channel: x}}}
      - {label: "accelerometer saturation", procedure: fault, expect: sensor,
         fault: {target: accelerometer, kind: saturation, magnitude: 0.04}}
      - {label: "accelerometer bias drift", procedure: fault, expect: sensor,
         fault: {target: accelerometer, kind: bias_drift, magnitude: 0.1}}
      - {label: "accelerometer gain change", procedure: fault, expect: sensor,
         fault: {target: accelerometer, kind: gain, magnitude: -0.3, options: {channel: x}}}
      - {label: "accelerometer spikes", procedure: fault, expect: sensor,
         fault: {target: accelerometer, kind: spikes, magnitude: 1.0, options: {rate_hz: 5.0}}}
      - {label: "mains pick-up", procedure: fault, expect: sensor,
         fault: {target: accelerometer, kind: mains, magnitude: 0.01, options: {mains_hz: 50.0}}}
