# One round of acoustic-beacon pings heard by a robot (§5.3.5, §6.4).
# Published by the simulator or an acoustic-modem driver on /<robot>/beacons.
#
# header.stamp:    time of the reading (sim time t_k in lockstep mode)
# header.frame_id: map (beacon positions below are in the map frame)
std_msgs/Header header

uint8 MODEL_RANGE = 0   # value[i] = distance robot -> beacon i
uint8 MODEL_TDOA = 1    # value[i] = distance to beacon i - distance to the reference beacon
                        # (time difference of arrival times the speed of sound)
uint8 model

# Beacon identifiers as the driver knows them (e.g. "b0"); same length as
# every array below.
string[] beacon_ids
# Beacon positions in the map frame, metres.
float64[] beacon_x
float64[] beacon_y
# The measurement for each beacon, metres (see model). NaN for a missed
# ping. In TDoA mode the reference beacon's own value is 0.
float64[] value
# Standard deviation of each measurement's Gaussian noise, metres.
float64[] std
# TDoA only: index (into the arrays above) of the reference beacon.
uint32 reference_index
# Probability that a reading is a reverberation outlier (uniform over the
# sensing range), as the driver estimates it; 0 if unknown.
float32 outlier_prob
# Largest value the sensor can report, metres (bounds the outlier model).
float32 max_range
