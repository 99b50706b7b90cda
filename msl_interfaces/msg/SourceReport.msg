# A gradient source reported by a search agent (/sources/reported) or
# confirmed by the MDP agent (/sources/confirmed).
#
# header.stamp:    time of the report
# header.frame_id: map
std_msgs/Header header

# Name of the robot that reports or confirms (e.g. "agent_0", "mdp_agent").
string robot
# Per-robot sequence number of this report (starts at 0).
uint32 id
# Estimated source position in the map frame, metres (z unused, 0).
geometry_msgs/Point position
# Radius of the position's uncertainty, metres (1-sigma; 0 if unknown).
float32 position_std
# Concentration measured at the time of the report (intensity units).
float32 concentration
# For confirmations: the id and robot of the report being confirmed
# ("" / 0 when the confirmation is not tied to one report).
string report_robot
uint32 report_id
