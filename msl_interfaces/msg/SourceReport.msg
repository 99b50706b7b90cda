# A gradient source reported by a search agent (/sources/reported), confirmed
# by the MDP agent (/sources/confirmed), or rejected by it (/sources/rejected).
#
# header.stamp:    stamp of the reading the decision answers (lockstep: the
#                  tick it was made on, so a run is reproducible from its seed)
# header.frame_id: map
std_msgs/Header header

uint8 STATUS_REPORTED = 0     # a search agent's report
uint8 STATUS_CONFIRMED = 1    # the MDP agent arrived and its own sensor saw the source
uint8 STATUS_REJECTED = 2     # the MDP agent arrived and saw no source there
uint8 STATUS_UNREACHABLE = 3  # the MDP agent gave the target up (no path / no progress)
uint8 status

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
# For confirmations and rejections: the id and robot of the report they answer
# ("" / 0 when not tied to one report).
string report_robot
uint32 report_id
# Why a report was rejected or given up ("" otherwise), human readable.
string reason
