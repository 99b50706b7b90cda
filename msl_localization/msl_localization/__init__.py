"""msl_localization package."""
