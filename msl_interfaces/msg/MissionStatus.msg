# The referee's view of the mission, on /mission/status (latched).
#
# header.stamp:    sim time of the last tick counted
# header.frame_id: map
std_msgs/Header header

uint8 STATE_WAITING = 0    # simulator up, waiting for controllers
uint8 STATE_RUNNING = 1
uint8 STATE_FINISHED = 2
uint8 state

# Why the mission ended: "" while running, else "all_sources", "coverage",
# "timeout" or "interrupted" (the report.json termination values).
string termination

uint64 tick
float64 sim_time_s
# Fraction of reachable free cells visited by any robot, 0..1.
float32 coverage
# Number of true sources, and how many of them are confirmed.
uint32 sources_total
uint32 sources_confirmed
uint32 reports_received
uint32 false_reports
# Reports the MDP agent rejected on arrival (its own sensor saw no source) and
# targets it gave up as unreachable (/sources/rejected).
uint32 reports_rejected
uint32 targets_unreachable
# Robots the simulator waits for, and those marked lost (silent too long).
string[] robots
string[] lost_robots
