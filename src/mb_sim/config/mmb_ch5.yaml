# mmb_ch5: Chapter 5 scaled-down micro magnetic bearing (MMB) motor of a portable optical drive, 1850 rpm,
# 12 slots / 9 poles, operated at Z_gap = 0.2 mm.  The dissertation gives the speed, unbalance, ring geometry, gaps,
# friction coefficient, contact size and axial-force range; the rotor mass properties, stiffness, damping and
# lengths are not given and are marked 'assumed' (estimates from the stated geometry).  Parameters not listed
# keep their wang2005 defaults (see mb_sim/params.py).
rotor_sim:
  ros__parameters:
    speed_hz: 30.833333333333332  # [Hz] Chapter 5: rated 1850 rpm
    U: 2.0e-08  # [kg m] Chapter 5: unbalance 0.002 g-cm of the original motor
    mu: 0.06  # [-] Chapter 5: kinetic friction coefficient of the thrust plate 0.06
    a_c: 1.25e-04  # [m] Chapter 5: contact 1/4 of the shaft diameter (shaft 1 mm: the inner ring ID, assumed), radius
    Fa: 2.469  # [N] assumed: mid value of the Chapter 5 axial-force maxima 1.339-3.599 N over Z_gap 0.1-0.3 mm
    ring_inner_id: 1.0e-03  # [m] Chapter 5: inner ring ID 1 mm
    ring_inner_od: 4.0e-03  # [m] Chapter 5: inner ring OD 4 mm
    ring_outer_id: 5.0e-03  # [m] Chapter 5: outer ring ID 5 mm
    ring_outer_od: 8.0e-03  # [m] Chapter 5: outer ring OD 8 mm
    ring_height: 3.6e-03  # [m] Chapter 5: both rings 3.6 mm (each two anti-parallel sub-rings: not in the ring model)
    Br: 1.32  # [T] Chapter 5: NdFeB N45
    Dz: 2.0e-04  # [m] Chapter 5: Z_gap = 0.2 mm in the experiment (stable 0.1-0.3 mm)
    clearance: 5.0e-04  # [m] Chapter 5 ring geometry: (5 - 4) mm / 2 radial gap (the motor air gap is 0.2 mm)
    rub_radius: 2.0e-03  # [m] Chapter 5: inner ring OD 4 mm / 2, where it meets the outer ring in a rub (touchdown = 1)
    m: 1.5e-03  # [kg] assumed: MQ ring 9.4/7/1.5 mm, yoke 9.8/0.4 mm, inner NdFeB ring, 1 mm shaft and hub
    Ip: 1.5e-08  # [kg m^2] assumed: m r^2 with r ~ 3.2 mm (rotor mass near the 9.4 mm MQ ring)
    It: 1.0e-08  # [kg m^2] assumed: Ip / It = 1.5 as a flat rotor (Table 2-1 ratio 1.67)
    k: 1293.0  # [N/m] assumed: Chapter 5 FEA radial force at Z_gap 0.2 mm (mean of 0.02956, 0.02215 N) over the 10 um design RRO, shared by two planes
    c: 0.129  # [N s/m] assumed: zeta 0.0655 of Table 2-1: c = zeta sqrt(2 k m) per plane
    l_up: 2.0e-03  # [m] assumed: the 3.6 mm ring stack above the CM
    l_low: 2.0e-03  # [m] assumed
    l3: 4.0e-03  # [m] assumed: CM to the pivot of a 1 mm shaft
    r_f: 2.5e-04  # [m] assumed: shaft end radius
    h_laser: 2.0e-03  # [m] assumed
    b_v: 0.0  # [N m s] assumed: no air-drag estimate for this rotor
    rolling_torque: 0.0  # [N m] magnetic bearings: no rolling-element running torque
    torque_max: 5.0e-04  # [N m] assumed: above the 1.93e-4 N m peak dragging torque of Chapter 5
    speed_kp: 7.2e-07  # [N m s/rad] assumed: wang2005 loop scaled by Ip (kp / Ip = 48 1/s)
    speed_ki: 7.2e-06  # [N m/rad] assumed: wang2005 loop scaled by Ip (ki / Ip = 478 1/s^2)
    dt: 5.0e-07  # [s] numerical: RK4 on the pivot's regularised friction, a stiff lateral damper mu N / v_reg = 1490 N s/m on the 0.44 g effective mass of the shaft end (rate 3.4e6 1/s) needs dt < 8e-7 s; 2e-5 s chattered (RRO 3.56 um against the converged 1.25 um, same at dt/2)
