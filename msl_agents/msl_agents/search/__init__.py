"""Search strategies and source detectors (pure cores, no rclpy).

:mod:`msl_agents.search.base` defines the interface every strategy and
detector implements; :mod:`msl_agents.search.peak` holds the scripted
searchers' baseline peak detector.
"""
