# How far a consumer has got through the simulation's output, for lock-step pacing: in "as fast as possible"
# mode the simulation never runs more than a set window of simulated time ahead of the slowest consumer it
# paces with, so that no sample is ever dropped.

# stamp: simulated time up to which this consumer has processed (and, for a recorder, written) all its inputs.
std_msgs/Header header

# The consumer's fully qualified node name, e.g. "/laser_displacement".
string node

# Input blocks processed since start [-], and samples it found missing in its inputs (gaps in first_index) [-].
uint64 blocks_processed
uint64 dropped_samples
