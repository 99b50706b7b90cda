"""Command-line introspection without the ros2 CLI (no wheel exists): ``msl-topic``, ``msl-node``.

Installed with ``msl_runtime`` (from ``msl_interfaces``), so every robot-side
install has them: they need only rclpy, the message packages and
``rcl_interfaces``, never the simulator.
"""
