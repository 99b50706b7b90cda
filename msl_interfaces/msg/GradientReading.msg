# One reading of a robot's gradient (concentration) sensor array: the five
# rays of the thesis, 45 degrees apart (§5.3.4, Fig. 5.9b; §5.4.1).
# Published by the simulator or a real sensor driver on /<robot>/gradient.
#
# header.stamp:    time of the reading (sim time t_k in lockstep mode)
# header.frame_id: <robot>/base_link (ray angles are measured in this frame)
std_msgs/Header header

# Direction of each ray in base_link, radians, counter-clockwise from the
# robot's forward axis (x). Same length as every array below.
float32[] ray_angles
# Length of the rays, metres: each value below is sampled at the ray's end.
float32 ray_length
# Concentration at each ray's end point, in the source's intensity units
# (dimensionless for the simulator). NaN where the ray ends in an obstacle
# or off the map, or where the sensor gave no value.
float32[] concentration
# True where the ray's end point is inside an obstacle or off the map
# (the thesis's sensor returns -1 there, §5.4.1).
bool[] obstacle
# Concentration measured at the robot's own position (same units), NaN if
# the driver has no centre sensor.
float32 center_concentration
# Standard deviation of the concentration noise, same units (0 if unknown).
float32 noise_std
