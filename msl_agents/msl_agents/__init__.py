"""msl_agents package."""
