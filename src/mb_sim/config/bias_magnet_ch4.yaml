# bias_magnet_ch4: the Chapter 4 MB motor (4 slots / 4 poles, 3720 rpm, Dz = 3e-4 m) with the bias magnet above
# the shaft as a tuned vibration absorber at 62 Hz and its upward axial pull 0.539 N.
# ROS parameters file of the rotor_sim node; every PARAMS entry, in table order.  Chapter 4 gives the speed, the
# bearing geometry, Dz, the net axial forces and the bias force; values not given there keep the Table 2-1 /
# wang2005 values (the same motor design) and say so; values marked 'assumed' are estimates.
rotor_sim:
  ros__parameters:
    m: 0.071  # [kg] assumed: not given in Chapter 4, wang2005 value (Table 2-1)
    Ip: 2.092e-05  # [kg m^2] assumed: not given in Chapter 4, wang2005 value (Table 2-1)
    It: 1.254e-05  # [kg m^2] assumed: not given in Chapter 4, wang2005 value (Table 2-1)
    speed_hz: 62.0  # [Hz] Chapter 4: 3720 rpm = 62 Hz
    mu: 0.01  # [-] assumed: not given in Chapter 4, wang2005 value (Table 2-1)
    Fa: 4.804  # [N] Chapter 4: net axial force -4.804 N without bias at Dz = 3e-4 m (preload less the 0.596 N wind force; the rig has no separate wind force; the load-cell value is taken as excluding the rotor weight: assumed)
    clearance: 0.0005  # [m] assumed: not given in Chapter 4, wang2005 value (Table 2-1)
    k_c: 0.0  # [N/m] assumed: not given in Chapter 4, wang2005 value (MODEL.md: dissertation's future work)
    k_from_geometry: 0.0  # [-] 1: k from the ring geometry (mb_sim.design.magnets)
    k: 774.0  # [N/m] assumed: not given in Chapter 4, wang2005 value (Table 2-1)
    c: 0.687  # [N s/m] assumed: not given in Chapter 4, wang2005 value (Table 2-1)
    U: 1e-06  # [kg m] assumed: not given in Chapter 4, wang2005 value (Table 2-1)
    l_up: 0.00365  # [m] Chapter 3 (Chapter 4: units 7.5e-3 m apart edge to edge, + 4e-3 m length = 11.5e-3 m between planes, as l_up + l_low)
    l_low: 0.00785  # [m] Chapter 3 (see l_up)
    l3: 0.012  # [m] wang2005 value (assumed: not given)
    r_f: 0.001  # [m] wang2005 value (assumed: not given)
    l_e: 0.0  # [m] wang2005 value (assumed: not given)
    h_laser: 0.005  # [m] wang2005 value (assumed: not given)
    a_c: 0.0005  # [m] assumed: not given in Chapter 4, wang2005 value (Chapter 2: "one third in diameter of the shaft" (3 mm shaft))
    b_v: 8.424888440568746e-09  # [N m s] wang2005 value (assumed: Couette air drag of the Chapter 3 motor gap at the ferrite ring ID)
    rolling_torque: 0.0  # [N m] magnetic bearings: no rolling-element running torque
    umf_2x: 0.0  # [N] off: MODEL.md: Chapter 2 reports 2X RRO of the 4:4 slot/pole motor, no value given
    umf_3x: 0.0  # [N] off: MODEL.md: Chapter 2 reports 3X RRO of the 4:4 slot/pole motor, no value given
    umf_2x_phase: 0.0  # [rad] off: assumed: not given
    umf_3x_phase: 0.0  # [rad] off: assumed: not given
    l_umf: 0.0  # [m] off: assumed: not given
    axial_6x: 0.0  # [N] off: Chapter 6: 6X axial harmonic of the fan motor, no force value given
    axial_12x: 0.0  # [N] off: Chapter 6: 12X axial harmonic of the fan motor, no force value given
    axial_6x_phase: 0.0  # [rad] off: assumed: not given
    axial_12x_phase: 0.0  # [rad] off: assumed: not given
    absorber_mass: 0.0378856635418385  # [kg] assumed: NdFeB 7500 kg/m^3 ring, OD 3.09e-2 m (the printed OD 3.09e-4 m is below the ID: read as a typo for 3.09e-2 m), ID 6e-3 m, length 7e-3 m (Chapter 4)
    absorber_stiffness: 5698.491226230174  # [N/m] assumed: tuned so that sqrt((k_a + k_ab) / m_a) / 2 pi = 62 Hz (Chapter 4: the bias magnet tuned to the rated speed)
    absorber_damping: 0.2951728792033479  # [N s/m] assumed: light, damping ratio 0.01 of the magnet on its mount (structural damping of the xy table)
    absorber_coupling: 50.84905660377359  # [N/m] assumed: point-dipole estimate 2 F_bias / D with D = D_bs,min 1.77e-2 m + half the magnet length (axial pull F ~ D^-4, radial stiffness -1/2 of the axial one)
    absorber_height: 0.007  # [m] assumed: shaft top 7e-3 m above the CM (above the upper bearing plane at 3.65e-3 m and its 2e-3 m half length)
    bias_force: 0.539  # [N] Chapter 4: bias-magnetic force 0.539 N at the local vibration minimum (Fig. 4-8(b))
    g: 9.8  # [m/s^2] assumed: not given in Chapter 4, wang2005 value (MODEL.md)
    base_mass: 0.5  # [kg] assumed: not given; the motor base with what it stands on (the Chapter 5 free-table value; the ratio with / without the magnet does not depend on it)
    ring_inner_id: 0.003  # [m] Chapter 4: inner ring ID 3e-3 m
    ring_inner_od: 0.006  # [m] Chapter 4: ID 3e-3 m + 2 x 1.5e-3 m radial thickness
    ring_outer_id: 0.007  # [m] Chapter 4: inner ring OD + 2 x 5e-4 m radial air gap
    ring_outer_od: 0.01  # [m] Chapter 4: outer ring ID + 2 x 1.5e-3 m radial thickness
    ring_height: 0.004  # [m] Chapter 4: bearing length 4e-3 m
    Br: 1.32  # [T] assumed: not given in Chapter 4, wang2005 value (Chapter 2)
    Dz: 0.0003  # [m] Chapter 4: Dz = 3e-4 m for Figs. 4-4(b, c) and the 0.539 N optimum (informational: k, c, Fa are set directly)
    dt: 0.0001  # [s] wang2005 value (numerical)
    pivot_stiffness: 1000000.0  # [N/m] wang2005 value (assumed: numerical)
    pivot_damping: 20.0  # [N s/m] wang2005 value (assumed: numerical)
    friction_v_reg: 0.0001  # [m/s] wang2005 value (assumed: numerical)
    speed_kp: 0.001  # [N m s/rad] wang2005 value (assumed: not given)
    speed_ki: 0.01  # [N m/rad] wang2005 value (assumed: not given)
    torque_max: 0.005  # [N m] wang2005 value (assumed: not given)
    hammer_peak_force: 0.5  # [N] wang2005 value (assumed: not given)
    hammer_duration: 0.001  # [s] wang2005 value (assumed: not given)
    unbalance_phase: 0.0  # [rad] wang2005 value (assumed: not given)
