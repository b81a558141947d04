# mbb_ch5: the Chapter 5 micro ball-bearing (MBB) motor, the conventional BLDC motor the MMB motor was made from
# ("replacing the two micro ball bearings", 0.002 g-cm unbalance, 1850 rpm, 12 slots / 9 poles).  Rotor, motor,
# speed loop and unbalance are those of mmb_ch5; the two magnetic bearing planes become two miniature
# deep-groove ball bearings (mb_sim.design.ball_bearing.MBB_681, size 681: 1 x 3 x 1 mm on the 1 mm shaft, internal
# design, play, preload and grease assumed there).  k, c, rolling_torque and b_v are computed by that module
# (tests/unit/test_ball_bearing.py holds this file to it); nothing here is fitted to a figure of the dissertation.
# The MBB motor has no pivot: mu = 0 makes the rig's pivot a frictionless axial stop that stands for the axial
# support of the preloaded bearings (no lateral force, no spin friction; the bearings' own friction is
# rolling_torque + b_v).  Parameters not listed keep their wang2005 defaults (see mb_sim/params.py).
rotor_sim:
  ros__parameters:
    speed_hz: 30.833333333333332  # [Hz] Chapter 5: rated 1850 rpm of the original MBB motor
    U: 2.0e-08  # [kg m] Chapter 5: unbalance 0.002 g-cm of the original motor
    mu: 0.0  # [-] no pivot: the axial stop is frictionless (it stands for the ball bearings' axial support)
    a_c: 1.25e-04  # [m] as mmb_ch5 (no effect with mu = 0)
    Fa: 0.0  # [N] no MMB ring offset force; the bearings' axial spring preload (1 N, assumed) is internal to them
    clearance: 5.0e-04  # [m] as mmb_ch5 (touchdown check only: the ball bearings never come near it)
    m: 1.5e-03  # [kg] assumed: the rotor of mmb_ch5
    Ip: 1.5e-08  # [kg m^2] assumed: as mmb_ch5
    It: 1.0e-08  # [kg m^2] assumed: as mmb_ch5
    k: 3952611.0  # [N/m] assumed: Hertz radial stiffness of one 681 bearing at 1 N axial preload (ball_bearing.radial_stiffness)
    c: 9.882  # [N s/m] assumed: Kraemer's low estimate 0.25e-5 s x k for a rolling bearing (ball_bearing.damping_coefficient)
    l_up: 2.0e-03  # [m] assumed: the bearings where the MMB ring stack sits, as mmb_ch5
    l_low: 2.0e-03  # [m] assumed: as mmb_ch5
    l3: 4.0e-03  # [m] assumed: as mmb_ch5
    r_f: 2.5e-04  # [m] assumed: as mmb_ch5
    h_laser: 2.0e-03  # [m] assumed: as mmb_ch5
    rolling_torque: 2.1268e-06  # [N m] assumed: Palmgren M1 + M0(1850 rpm)/3 of two 681 bearings (ball_bearing.linearised_loss)
    b_v: 1.0923e-08  # [N m s] assumed: the speed-linear 2/3 M0(1850 rpm) of two bearings over the rated rate (ball_bearing.linearised_loss)
    torque_max: 5.0e-04  # [N m] assumed: as mmb_ch5
    speed_kp: 7.2e-07  # [N m s/rad] assumed: as mmb_ch5
    speed_ki: 7.2e-06  # [N m/rad] assumed: as mmb_ch5
    dt: 5.0e-06  # [s] numerical: the stiff bearing modes (cylindrical sqrt(2 k / m) = 11.6 kHz) give omega dt = 0.36 for RK4
