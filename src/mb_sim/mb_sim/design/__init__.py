"""Design calculators on the rig's parameters: plain numpy/scipy, no ROS.

magnets       stiffness and axial force of a permanent-magnet ring bearing from its geometry
ball_bearing  friction torque of the miniature ball bearings the magnetic bearing replaces (Palmgren)
"""
