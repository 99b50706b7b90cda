"""msl_sim package."""
