"""Recording like rosbag2 (MCAP, raw CDR bytes, schemas from the installed ``.msg`` files) and replay.

``schema``, ``writer`` and ``reader`` are pure Python; ``recorder`` and ``replay`` are the ROS nodes.
"""
