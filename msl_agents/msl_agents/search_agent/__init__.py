"""The ``search-agent`` node and its pure parts.

* :mod:`~msl_agents.search_agent.config`: the typed parameters (one frozen dataclass);
* :mod:`~msl_agents.search_agent.ticks`: pairing gradient and pose by stamp (lockstep);
* :mod:`~msl_agents.search_agent.core`: one tick of strategy, detector and coverage copies;
* :mod:`~msl_agents.search_agent.node`: the rclpy shell (the only module importing rclpy).
"""
