"""The physical elements of the rotor model of MODEL.md, one per module, each as plain numpy reference code.

rotor           attitude kinematics (quaternion) and the Newton-Euler equations of the rigid rotor
bearing         the two radial magnetic bearing planes (stiffness, its asymmetry, cross-coupling, damping)
pivot           the unilateral pivot contact with Coulomb friction
motor           the speed loop's drive torque and the torque losses about the spin axis
unbalance       the rotating mass-unbalance force
magnetic_force  the unbalanced magnetic force of the motor (2X, 3X radial; 6X, 12X axial)
absorber        the bias magnet above the shaft (Chapter 4), a tuned vibration absorber
clearance       the radial air gap of the bearings and the touchdown event
rub             the rub at the bearing rings past the clearance (touchdown = 1): contact force and friction
hammer          the half-sine impulse-hammer pulse
reference       the right-hand side as the sum of the elements (what the compiled kernel must equal)

The state layout they read is that of ``mb_sim.state``.
"""
