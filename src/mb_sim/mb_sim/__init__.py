"""mb_sim: the physics of the mb-rig rotor (no ROS imports here; the node lives beside it)."""

from .params import PARAMS, ParameterError, ParamSpec, resolve_params

__all__ = ["PARAMS", "ParamSpec", "ParameterError", "resolve_params"]
