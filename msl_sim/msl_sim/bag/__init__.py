"""MCAP bag tools: ``msl-bag record | play | info | reindex`` (rosbag2-compatible bags).

Pure core (no rclpy): :mod:`.schema` (message definitions), :mod:`.qos_yaml`
(offered QoS profiles), :mod:`.metadata` (``metadata.yaml``), :mod:`.writer`,
:mod:`.reader` (messages, summary, recovery). Thin rclpy shells:
:mod:`.recorder_node`, :mod:`.player_node`; command line: :mod:`.cli`.
"""
