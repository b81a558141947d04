"""Watching a running rig: the Foxglove live view and topic tools for installs without ros2cli."""
