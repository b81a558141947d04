# Something that happened on the rig, stamped with the simulated time it happened.

uint8 RUN_STARTED = 0
uint8 RUN_FINISHED = 1
uint8 SPEED_REACHED = 2
uint8 IMPULSE_APPLIED = 3
uint8 TOUCHDOWN = 4
uint8 PARAMETER_CHANGED = 5
uint8 RESET = 6
uint8 STEP_STARTED = 7
uint8 ERROR = 8
# real-time mode fell behind the wall clock (value: the real-time factor achieved); once per episode
uint8 REALTIME_LAG = 9
# a fault began on the rig (keys: fault, target, mode, ...); value: its magnitude in value_unit
uint8 FAULT_INJECTED = 10
# a fault ended (its duration ran out or it was cleared): the rig is as it was before it
uint8 FAULT_CLEARED = 11
# a monitor raised an alarm (keys: check, category, level, ...); value: the figure that crossed its limit
uint8 ALARM = 12
# a monitor's alarm went back below its limit
uint8 ALARM_CLEARED = 13
# a bearing point reached the clearance with touchdown = rub: the ring pushes back and the rotor rubs on, the run
# goes on (keys: plane, time_s, radial_m, clearance_m; value: the radial displacement [m]); once per episode of
# contact (a new one after RUB_QUIET_S = 1 s without contact)
uint8 RUB = 14

# stamp: simulated time of the event.
std_msgs/Header header

# One of the constants above.
uint8 type

# Who reports it (node name) and a human-readable description.
string source
string description

# The event's main figure in SI, with its unit (e.g. impulse [N s], speed [Hz], touchdown gap [m]); NaN never
# appears: value_unit is empty when there is no figure.
float64 value
string value_unit

# Further details as parallel key/value strings (e.g. plane=upper, parameter=speed_hz).
string[] keys
string[] values
