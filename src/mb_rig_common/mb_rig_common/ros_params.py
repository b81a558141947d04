"""ROS parameters of the rig's nodes.

ROS parameters of the rig's nodes: descriptors from a description and a range, and a parameter table (name -> spec with
unit, range, source and the "assumed" flag) declared on a node in one call.
"""
from __future__ import annotations

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor


def descriptor(description: str, low=None, high=None, read_only: bool = False,
               dynamic_typing: bool = False) -> ParameterDescriptor:
    """A ParameterDescriptor with the range ``[low, high]``.

    A ParameterDescriptor with the range ``[low, high]``: floating point when either bound is a float, integer when both
    are ints, none when they are None.
    """
    d = ParameterDescriptor(description=description, read_only=read_only, dynamic_typing=dynamic_typing)
    if low is not None and high is not None:
        if isinstance(low, float) or isinstance(high, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)]
        else:
            d.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
    return d


def spec_descriptor(spec) -> ParameterDescriptor:
    """The descriptor of a parameter-table entry.

    The descriptor of a parameter-table entry (``description``, ``unit``, ``source``, ``minimum``, ``maximum``, as
    :class:`mb_sim.params.ParamSpec`): the range ROS enforces, dynamic typing so that ``-p k:=800`` (an integer) is
    taken as 800.0.
    """
    return descriptor(f'{spec.description} [{spec.unit}] ({spec.source})', float(spec.minimum),
                      float(spec.maximum), dynamic_typing=True)


def declare_table(node, table) -> None:
    """Declare every entry of a parameter table (name -> spec) on ``node`` at its default."""
    for spec in table.values():
        node.declare_parameter(spec.name, float(spec.default), spec_descriptor(spec))


def declare_plain(node, entries) -> None:
    """Declare ``(name, default, description)`` entries without a range."""
    for name, default, text in entries:
        node.declare_parameter(name, default, ParameterDescriptor(description=text))
