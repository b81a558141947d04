# Damping identified from a free decay (log decrement, or a damped-sinusoid fit of a heavily damped one), as the
# dissertation's impulse test does.

uint8 OK = 0
uint8 TOO_SHORT = 1
uint8 NO_DECAY = 2
uint8 GAP = 3
uint8 NOT_ENOUGH_PEAKS = 4
# the peaks fall on a straight line, not an exponential (Coulomb friction: stick-slip at the pivot): no linear zeta
uint8 NOT_EXPONENTIAL = 5

# stamp: simulated time of the end of the analysed record.
std_msgs/Header header

# One of the constants above, and a sentence saying why when not OK. Numbers below are 0 unless status is OK.
uint8 status
string status_text

# The topic analysed and the channel used.
string source_topic
string channel

# Damping ratio [-], its 1-sigma uncertainty [-], natural and damped frequency [Hz], log decrement per cycle [-].
float64 zeta
float64 zeta_uncertainty
float64 fn_hz
float64 fn_hz_uncertainty
float64 fd_hz
float64 delta

# Peaks used in the fit, and the time span they cover [s].
uint32 peaks_used
float64 span_s

# With a modal mass: stiffness k = m wn^2 [N/m], damping c = zeta 2 m wn [N s/m], the mass used [kg]
# (all 0 when no mass is given).
float64 mass_kg
float64 k_n_per_m
float64 c_ns_per_m

# Half-power-bandwidth cross-check from the hammer FRF (H1); 0 when no hammer force was recorded.
float64 zeta_half_power
float64 fn_half_power_hz
float64 coherence_at_fn
