"""msl_planner package."""
