"""mb_rig_common: the small ROS layer every node of the rig shares, and nothing physical.

topics      every topic and service name of the rig, one definition each
qos         the QoS profiles, chosen once per kind of stream
events      ``event_detail``: the key/value details of a ``RigEvent``
stamps      simulated time in seconds / nanoseconds <-> ``builtin_interfaces/Time``
progress    ``ProgressReporter``: the ``/rig/progress`` lock-step (ready handshake, throttled reports)
ros_params  ``ParameterDescriptor`` from a description and a range; declaring a node's parameters
diagnostics ``Health``: a node's status on ``/diagnostics`` at 1 Hz of wall time
spin        ``init`` and ``start_and_spin``: the stop signals, start-up, refused parameters (exit 2), clean shut-down
numbers     ``finite_or_none`` / ``finite_or_zero``: one rule for NaN in JSON and in messages
quantities  whole revolutions, order fit, synchronous average, RRO and TIR: one definition each (simulator and
            analyses)

``events``, ``numbers``, ``quantities``, ``stamps`` and ``topics`` import no rclpy; the others do.
"""
