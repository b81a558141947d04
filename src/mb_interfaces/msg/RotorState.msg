# The simulated rotor's state at one instant (truth, not a measurement). SI units throughout.

# stamp: simulated time; frame_id: "stator" (inertial XYZ, Z up, origin at the nominal pivot point).
std_msgs/Header header

# Centre-of-mass position [m] and velocity [m/s] in the inertial frame.
geometry_msgs/Vector3 position
geometry_msgs/Vector3 velocity

# Attitude: the rotor axis tilt as two small angles about inertial X and Y [rad], and the spin angle [rad].
float64 tilt_x
float64 tilt_y
float64 spin_angle

# Attitude as a unit quaternion (body to inertial), for tools that want it.
geometry_msgs/Quaternion orientation

# Angular velocity in the body frame xyz [rad/s].
geometry_msgs/Vector3 angular_velocity

# Spin speed about the body z axis [Hz] and the commanded speed [Hz].
float64 speed_hz
float64 commanded_speed_hz

# Motor drive torque about the spin axis [N m] and the friction torque loss it works against [N m].
float64 drive_torque_nm
float64 friction_torque_nm

# Pivot normal force [N] (0 when the pivot lifts off).
float64 pivot_normal_force_n

# Radial displacement of the upper and lower bearing points [m] and the radial clearance [m].
float64 upper_bearing_radial_m
float64 lower_bearing_radial_m
float64 clearance_m

# True once a bearing point has reached the clearance; the simulation stops there.
bool touchdown
