"""msl_runtime: the robot-side runtime shared by every node of the stack.

Installed from the ``msl_interfaces`` package (``ament_python_install_package``),
so a robot that runs real drivers needs only the messages and this runtime, not
the simulator. It depends on nothing but numpy, PyYAML, rclpy and the message
packages; only :mod:`msl_runtime.ros_common`, :mod:`msl_runtime.container` and
:mod:`msl_runtime.tools` (msl-topic, msl-node) import rclpy.

Modules:

* :mod:`~msl_runtime.contract` — every topic name, QoS and frame (pure data);
* :mod:`~msl_runtime.errors` — the error hierarchy and exit code 2;
* :mod:`~msl_runtime.params` — typed node parameters from one dataclass;
* :mod:`~msl_runtime.ros_common` — QoS conversion, time, throttling, the node runner;
* :mod:`~msl_runtime.msgconv` — numpy ↔ message conversions (one OccupancyGrid conversion);
* :mod:`~msl_runtime.grid` — :class:`~msl_runtime.grid.GridMap`, the one grid type;
* :mod:`~msl_runtime.geometry` — ``wrap_angle``;
* :mod:`~msl_runtime.waypoints` — grid routing and a waypoint follower.
"""

__version__ = "0.2.0"
