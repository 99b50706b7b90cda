"""The mission benchmark: headless runner, statistics, report and ``msl-benchmark``.

Offline tool: it composes the agents' cores (search strategies, detector),
the planner's MDP agent core and the localization filters on the simulator's
world model (``msl_sim.world`` / ``batch`` / ``scenario``, imported here only).
"""
