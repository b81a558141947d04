# A block of consecutive samples from one instrument (or from the simulation's truth output).
# Samples are equally spaced in time; block k+1 starts at first_index = first_index_k + samples_per_channel_k,
# so a subscriber detects a gap as a jump in first_index, never by guessing from stamps.

# stamp: simulated time of the first sample of the block; frame_id: the frame the channels are expressed in
# ("stator" = inertial XYZ, "rotor" = body xyz).
std_msgs/Header header

# Instrument name, e.g. "laser_displacement", "accelerometer", "truth".
string sensor

# Where the instrument sits, e.g. "yoke_bush" (laser target), "rotor", "base", "pivot", "shaft".
string location

# Samples per second per channel [Hz].
float64 sample_rate_hz

# Index of the first sample of this block in the instrument's sample stream since its last reset [-].
uint64 first_index

# One name and one SI unit per channel, e.g. ["x", "y"] and ["m", "m"].
string[] channel_names
string[] units

# Samples in each channel of this block [-].
uint32 samples_per_channel

# The samples, channel-major: data[c * samples_per_channel + i] is sample i of channel c, in units[c].
float64[] data

# Quantisation step of each channel in its unit (0 where the channel is not quantised).
float64[] resolution
