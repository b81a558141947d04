# fan_ch6: the Chapter 6 mobile flat fan motor M4 (6 slots / 8 poles, asymmetric magnetic sheet, 6360 rpm, sleeve
# bearing on a pivot) with its axial preload and the 6X / 12X axial force harmonics of the unbalanced magnetic pull.
# ROS parameters file of the rotor_sim node; every PARAMS entry, in table order.  Chapter 6 gives the speed, the
# magnet and sleeve geometry, the clearance, the mean axial force and its 6X / 12X harmonics (FEM, Fig. 6-3);
# the rest is marked 'assumed'.  The sleeve bearing is modelled by the rig's two linear bearing planes; the
# magnetic-bearing ring entries are not used by this motor (wang2005 values kept).
rotor_sim:
  ros__parameters:
    m: 0.0025  # [kg] assumed: not given; NdFeB ring magnet (r 2e-3 to 4e-3 m, 5e-3 m long, 7500 kg/m^3: 1.41 g) + iron yoke (0.6 mm: 0.64 g) + hub and blades about 0.45 g
    Ip: 3.7e-08  # [kg m^2] assumed: not given; magnet 1/2 m (ri^2 + ro^2) 1.41e-8 + yoke 1.18e-8 + hub and blades 1.1e-8 kg m^2
    It: 2.4e-08  # [kg m^2] assumed: not given; flat rotor: Ip / 2 + m L^2 / 12 with L = 5e-3 m
    speed_hz: 106.0  # [Hz] Chapter 6: rated 6360 rpm
    mu: 0.01  # [-] assumed: not given (wang2005 value)
    Fa: 0.02795  # [N] Chapter 6: mean axial (preload) force of motor M4 by FEM, 27.95 mN (measured 26.83 mN)
    clearance: 4e-06  # [m] Chapter 6: sleeve bearing clearance 4 um
    k_c: 0.0  # [N/m] assumed: not given in Chapter 6, wang2005 value (MODEL.md: dissertation's future work)
    k_from_geometry: 0.0  # [-] 1: k from the ring geometry (mb_sim.design.magnets)
    k: 5000.0  # [N/m] assumed: not given; sleeve bearing radial stiffness per plane (radial mode near 320 Hz, away from 6X and 12X)
    c: 0.5  # [N s/m] assumed: not given; sleeve bearing damping per plane (radial mode damping ratio about 0.1)
    U: 1e-09  # [kg m] assumed: not given; small unbalance (1X runout far inside the 4 um clearance)
    l_up: 0.00125  # [m] assumed: sleeve 2.5e-3 m long (Chapter 6) as two planes at its ends, CM at its middle
    l_low: 0.00125  # [m] assumed: see l_up
    l3: 0.003  # [m] assumed: not given; shaft bottom 3e-3 m below the CM
    r_f: 0.0004  # [m] assumed: shaft end radius = sleeve inner radius 4e-4 m (Chapter 6)
    l_e: 0.0  # [m] wang2005 value (assumed: not given)
    h_laser: 0.002  # [m] assumed: not given; laser target on the hub 2e-3 m above the CM
    a_c: 0.000133  # [m] assumed: contact one third of the 0.8 mm shaft diameter (the Chapter 2 rule), as a radius
    b_v: 1.8449333772632236e-10  # [N m s] assumed: Couette drag 2 pi mu_air R^3 L / gap of the rotor (R 4.6e-3 m, L 5e-3 m) over the 3e-4 m axial air gap (Chapter 6); blade aerodynamics not modelled
    rolling_torque: 0.0  # [N m] magnetic bearings: no rolling-element running torque
    umf_2x: 0.0  # [N] off: wang2005 value (MODEL.md: Chapter 2 reports 2X RRO of the 4:4 slot/pole motor, no value given)
    umf_3x: 0.0  # [N] off: wang2005 value (MODEL.md: Chapter 2 reports 3X RRO of the 4:4 slot/pole motor, no value given)
    umf_2x_phase: 0.0  # [rad] off: wang2005 value (assumed: not given)
    umf_3x_phase: 0.0  # [rad] off: wang2005 value (assumed: not given)
    l_umf: 0.0  # [m] off: wang2005 value (assumed: not given)
    axial_6x: 0.00166  # [N] Chapter 6: 6X axial force harmonic of motor M4 by FEM, 1.66 mN (0-pk assumed)
    axial_12x: 0.00012  # [N] Chapter 6: 12X axial force harmonic of motor M4 by FEM, 0.12 mN (0-pk assumed)
    axial_6x_phase: 0.0  # [rad] wang2005 value (assumed: not given)
    axial_12x_phase: 0.0  # [rad] wang2005 value (assumed: not given)
    absorber_mass: 0.0  # [kg] off: wang2005 value (Chapter 4: bias magnet; off by default)
    absorber_stiffness: 0.0  # [N/m] off: wang2005 value (Chapter 4: not given; off by default)
    absorber_damping: 0.0  # [N s/m] off: wang2005 value (Chapter 4: not given; off by default)
    absorber_coupling: 0.0  # [N/m] off: wang2005 value (Chapter 4: not given; off by default)
    absorber_height: 0.0  # [m] off: wang2005 value (Chapter 4: not given; off by default)
    bias_force: 0.0  # [N] off: wang2005 value (Chapter 4: 0.539 N at the vibration minimum; off by default)
    g: 9.8  # [m/s^2] assumed: not given in Chapter 6, wang2005 value (MODEL.md)
    base_mass: 0.01  # [kg] assumed: not given; the fan motor with its frame and PCB (about 5 g) and a miniature accelerometer (about 5 g) hanging free; the dissertation weighs neither
    ring_inner_id: 0.003  # [m] not used (no magnetic bearing in this motor): wang2005 value (Chapter 2)
    ring_inner_od: 0.006  # [m] not used (no magnetic bearing in this motor): wang2005 value (Chapter 2)
    ring_outer_id: 0.007  # [m] not used (no magnetic bearing in this motor): wang2005 value (Chapter 2)
    ring_outer_od: 0.01  # [m] not used (no magnetic bearing in this motor): wang2005 value (Chapter 2)
    ring_height: 0.004  # [m] not used (no magnetic bearing in this motor): wang2005 value (Chapter 2)
    Br: 1.32  # [T] not used (no magnetic bearing in this motor): wang2005 value (Chapter 2)
    Dz: 0.0  # [m] not used (no magnetic bearing in this motor): wang2005 value (Table 2-2)
    dt: 2e-05  # [s] assumed: numerical: resolves the axial contact mode sqrt(k_p / m) / 2 pi = 3.2 kHz and the 12X ripple at 1.27 kHz
    pivot_stiffness: 1000000.0  # [N/m] wang2005 value (assumed: numerical)
    pivot_damping: 4.0  # [N s/m] assumed: numerical: axial contact mode damping ratio about 0.04 as in wang2005
    friction_v_reg: 0.0001  # [m/s] wang2005 value (assumed: numerical)
    speed_kp: 1e-06  # [N m s/rad] assumed: wang2005 gain scaled by the polar inertia
    speed_ki: 1e-05  # [N m/rad] assumed: wang2005 gain scaled by the polar inertia
    torque_max: 0.0001  # [N m] assumed: not given (25 mA rated current)
    hammer_peak_force: 0.001  # [N] assumed: small enough for the 4 um clearance
    hammer_duration: 0.0002  # [s] assumed: shorter pulse for the 320 Hz radial mode
    unbalance_phase: 0.0  # [rad] wang2005 value (assumed: not given)
