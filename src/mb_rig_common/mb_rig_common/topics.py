"""Every topic and service name of the rig (one definition each; nodes, campaigns, recorder and tests use these).

No rclpy here: plain strings.
"""
from __future__ import annotations

CLOCK = '/clock'
TRUTH = '/rig/truth'          # mb_interfaces/SampleBlock, the simulation's exact output at the truth rate
STATE = '/rig/state'          # mb_interfaces/RotorState, at a low rate
EVENTS = '/rig/events'        # mb_interfaces/RigEvent
PROGRESS = '/rig/progress'    # mb_interfaces/Progress, the lock-step of fast mode
DIAGNOSTICS = '/diagnostics'  # diagnostic_msgs/DiagnosticArray, every node's health at 1 Hz of wall time

SENSOR_PREFIX = '/sensors/'
ANALYSIS_PREFIX = '/analysis/'

# the analysis results: result key -> topic
DAMPING = '/analysis/damping'      # mb_interfaces/DampingEstimate
RUNOUT = '/analysis/runout'        # mb_interfaces/RunoutHarmonics
FRICTION = '/analysis/friction'    # mb_interfaces/FrictionCurve
RESULTS = {'damping': DAMPING, 'runout': RUNOUT, 'friction': FRICTION}

# the instruments each analysis node reads by default: node -> {topic parameter: instrument}, the first one its
# record (input_topic), the others what it fits with it
ANALYSIS_INPUTS = {
    'damping_estimator': {'input_topic': 'accelerometer', 'force_topic': 'hammer_force'},
    'runout_analyzer': {'input_topic': 'laser_displacement', 'tachometer_topic': 'tachometer'},
    'friction_analyzer': {'input_topic': 'torque_meter', 'tachometer_topic': 'tachometer'},
}

# node names and their services
ROTOR_SIM = 'rotor_sim'
RECORDER = 'recorder'
REPLAY = 'replay'
FIRE_HAMMER = '/rotor_sim/fire_hammer'
RESET = '/rotor_sim/reset'
RECORDER_STOP = '/recorder/stop'
RECORDER_CLOSE = '/recorder/close'
PROCEDURE_ACTION = '/run_procedure'


def sensor(instrument: str) -> str:
    """The SampleBlock topic of an instrument, e.g. ``sensor('laser_displacement')``."""
    return SENSOR_PREFIX + instrument
