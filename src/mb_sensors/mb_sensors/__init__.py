"""mb_sensors: the rig's instruments (pure models in :mod:`mb_sensors.models`, ROS nodes in :mod:`mb_sensors.nodes`)."""
