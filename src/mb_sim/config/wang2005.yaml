# wang2005: the Table 2-1 MB motor as fixed by MODEL.md
# ROS parameters file of the rotor_sim node; every PARAMS entry, in table order.
# Values marked 'assumed' are not given by the dissertation (see mb_sim/params.py for each source).
rotor_sim:
  ros__parameters:
    m: 0.071  # [kg] Table 2-1
    Ip: 2.092e-05  # [kg m^2] Table 2-1
    It: 1.254e-05  # [kg m^2] Table 2-1
    speed_hz: 60.5  # [Hz] Table 2-1 (rated 3840 rpm elsewhere)
    mu: 0.01  # [-] Table 2-1
    Fa: 1.887  # [N] Table 2-1
    clearance: 0.0005  # [m] Table 2-1
    touchdown: 0.0  # [-] 0 = stop at the clearance (MODEL.md 7); 1 = rub on
    rub_stiffness: 1000000.0  # [N/m] assumed: numerical penalty of the rub contact (touchdown = 1)
    rub_damping: 50.0  # [N s/m] assumed: numerical, contact damping ratio about 0.1 (touchdown = 1)
    mu_rub: 0.2  # [-] assumed: dry friction of the rings in a rub (touchdown = 1)
    rub_radius: 0.003  # [m] Chapter 2: ring_inner_od / 2, where the rotating ring meets the stator ring (touchdown = 1)
    k_c: 0.0  # [N/m] MODEL.md: dissertation's future work
    k_from_geometry: 0.0  # [-] 1: k from the ring geometry (mb_sim.design.magnets)
    k: 774.0  # [N/m] Table 2-1
    c: 0.687  # [N s/m] Table 2-1
    k_asym_up: 0.0  # [-] healthy: isotropic upper bearing (k_y = k (1 - k_asym_up))
    k_asym_low: 0.0  # [-] healthy: isotropic lower bearing (k_y = k (1 - k_asym_low))
    U: 1e-06  # [kg m] Table 2-1
    l_up: 0.00365  # [m] Chapter 3
    l_low: 0.00785  # [m] Chapter 3
    l3: 0.012  # [m] assumed: not given
    r_f: 0.001  # [m] assumed: not given
    l_e: 0.0  # [m] assumed: not given
    h_laser: 0.005  # [m] assumed: not given
    a_c: 0.0005  # [m] Chapter 2: "one third in diameter of the shaft" (3 mm shaft)
    pivot_friction: 0.0  # [-] pivot friction law: 0 = Coulomb, the dissertation's eq. 19 (MODEL.md 4); 1 = Contensou
    b_v: 8.424888440568746e-09  # [N m s] assumed: Couette air drag 2 pi mu_air R^3 L / gap of the 0.7 mm motor gap at the ferrite ring ID (R 15.7 mm, L 13.4 mm; Chapter 3), see mb_sim/params.py
    rolling_torque: 0.0  # [N m] magnetic bearings: no rolling-element running torque
    umf_2x: 0.0  # [N] off: Chapter 2 reports 2X RRO of the 4:4 slot/pole motor, no force value given
    umf_3x: 0.0  # [N] off: Chapter 2 reports 3X RRO of the 4:4 slot/pole motor, no force value given
    umf_2x_phase: 0.0  # [rad] assumed: not given
    umf_3x_phase: 0.0  # [rad] assumed: not given
    l_umf: 0.0  # [m] assumed: not given
    axial_6x: 0.0  # [N] off (Chapter 6 fan motor only)
    axial_12x: 0.0  # [N] off (Chapter 6 fan motor only)
    axial_6x_phase: 0.0  # [rad] assumed: not given
    axial_12x_phase: 0.0  # [rad] assumed: not given
    absorber_mass: 0.0  # [kg] off (Chapter 4 bias magnet only)
    absorber_stiffness: 0.0  # [N/m] off (Chapter 4 bias magnet only)
    absorber_damping: 0.0  # [N s/m] off (Chapter 4 bias magnet only)
    absorber_coupling: 0.0  # [N/m] off (Chapter 4 bias magnet only)
    absorber_height: 0.0  # [m] off (Chapter 4 bias magnet only)
    bias_force: 0.0  # [N] off (Chapter 4 bias magnet only)
    g: 9.8  # [m/s^2] MODEL.md
    base_mass: 0.5  # [kg] assumed: the dissertation weighs no base (Chapters 4-6); output only (the accelerometer on the base)
    ring_inner_id: 0.003  # [m] Chapter 2
    ring_inner_od: 0.006  # [m] Chapter 2
    ring_outer_id: 0.007  # [m] Chapter 2
    ring_outer_od: 0.01  # [m] Chapter 2
    ring_height: 0.004  # [m] Chapter 2
    Br: 1.32  # [T] Chapter 2
    Dz: 0.0  # [m] Table 2-2
    dt: 0.0001  # [s] assumed: numerical
    pivot_stiffness: 1000000.0  # [N/m] assumed: numerical
    pivot_damping: 20.0  # [N s/m] assumed: numerical
    friction_v_reg: 0.0001  # [m/s] assumed: numerical
    speed_kp: 0.001  # [N m s/rad] assumed: not given
    speed_ki: 0.01  # [N m/rad] assumed: not given
    torque_max: 0.005  # [N m] assumed: not given
    hammer_peak_force: 0.5  # [N] assumed: not given
    hammer_duration: 0.001  # [s] assumed: not given
    unbalance_phase: 0.0  # [rad] assumed: not given
