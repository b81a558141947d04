"""mb_recording: recording like rosbag2 (MCAP, raw CDR bytes, schemas from the installed ``.msg`` files) and replay.

As ``rosbag2_py`` is to ``ros2bag``: the library needs no rclpy, the nodes sit on top.

library (no rclpy)
    ``writer``   McapRecordingWriter: a rosbag2-style bag (split files, metadata.yaml, the rig's configuration)
    ``reader``   read_recording: every message of a bag or file, with a damage report for a cut or broken file
    ``schema``   message definitions, type hashes and QoS profiles as rosbag2 records them
    ``cdr``      read_sample_block: a SampleBlock's CDR bytes as numpy arrays, without rclpy
nodes
    ``recorder`` the ``recorder`` node (``ros2 bag record`` for the rig, progress on /rig/progress)
    ``replay``   the ``replay`` node (``ros2 bag play``, /clock, lock-step with the consumers)
"""
