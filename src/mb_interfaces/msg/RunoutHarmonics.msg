# Radial runout (RRO) at a measured point over whole revolutions, and its order spectrum.
# x(t) = sum_k A_k cos(k theta(t) + phi_k), theta the shaft angle.

uint8 OK = 0
uint8 TOO_SHORT = 1
uint8 GAP = 2
uint8 NO_SPEED = 3

# stamp: simulated time of the end of the analysed record.
std_msgs/Header header

# One of the constants above, and a sentence saying why when not OK; the topic analysed.
uint8 status
string status_text
string source_topic

# Mean spin speed over the record [Hz] and whole revolutions analysed [-].
float64 speed_hz
uint32 revolutions

# Runout peak-to-peak [m] along X and Y, and their root-sum-square as the dissertation defines RRO [m].
float64 rro_x_pkpk_m
float64 rro_y_pkpk_m
float64 rro_pkpk_m

# Orders k (1 = once per revolution) and, per order, the 0-pk amplitude [m] and phase [deg] along X and Y,
# and the 0-pk amplitude of the radial displacement (the circular orbit's radius for a pure order) [m].
uint32[] orders
float64[] amplitude_x_0pk_m
float64[] phase_x_deg
float64[] amplitude_y_0pk_m
float64[] phase_y_deg
float64[] amplitude_radial_0pk_m
