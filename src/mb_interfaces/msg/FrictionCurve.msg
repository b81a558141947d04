# Friction torque loss against speed, and the straight line fitted to it: T = slope * rpm + intercept.

uint8 OK = 0
uint8 TOO_FEW_POINTS = 1
uint8 GAP = 2

# stamp: simulated time of the last point of the curve.
std_msgs/Header header

# One of the constants above, and a sentence saying why when not OK; the topic analysed.
uint8 status
string status_text
string source_topic

# The measured points: speed [rpm], mean torque [N m] and its standard error [N m].
float64[] speeds_rpm
float64[] torques_nm
float64[] torque_std_err_nm

# Fitted line and 1-sigma uncertainties [N m / rpm], [N m].
float64 slope_nm_per_rpm
float64 slope_uncertainty
float64 intercept_nm
float64 intercept_uncertainty

# The reference curve it is compared with (e.g. "ball_bearing_fig_2_16"): its slope and intercept, and the
# ratio of this curve's torque to the reference's at reference_speed_rpm [-].
string reference_name
float64 reference_slope_nm_per_rpm
float64 reference_intercept_nm
float64 reference_speed_rpm
float64 ratio_to_reference
