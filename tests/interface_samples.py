"""Deterministic, non-default values for every field of every mb_interfaces message (used on both ends of the
interface round-trip test, so the receiver knows exactly what the sender put in)."""
import array
import importlib
from pathlib import Path

MESSAGES = ['SampleBlock', 'RotorState', 'RigEvent', 'DampingEstimate', 'RunoutHarmonics', 'FrictionCurve',
            'Progress']
SERVICES = ['FireHammer', 'InjectFault']
ACTIONS = ['RunProcedure']


def message_types():
    """(topic name, class) for each message, including the service and action parts, which are messages too."""
    msg = importlib.import_module('mb_interfaces.msg')
    srv = importlib.import_module('mb_interfaces.srv')
    action = importlib.import_module('mb_interfaces.action')
    types = [(name, getattr(msg, name)) for name in MESSAGES]
    for name in SERVICES:
        cls = getattr(srv, name)
        types += [(f'{name}_Request', cls.Request), (f'{name}_Response', cls.Response)]
    for name in ACTIONS:
        cls = getattr(action, name)
        types += [(f'{name}_Goal', cls.Goal), (f'{name}_Result', cls.Result), (f'{name}_Feedback', cls.Feedback)]
    return types


def _value(field_type: str, seed: int):
    base, _, rest = field_type.partition('<')
    if base == 'sequence':
        inner = rest.rstrip('>')
        return [_value(inner, seed + i) for i in range(3)]
    if base in ('double', 'float'):
        return 0.25 * seed + 0.125
    if base.startswith(('uint', 'int', 'octet', 'char')):
        return seed % 200 + 1
    if base == 'boolean':
        return True
    if base == 'string':
        return f'value-{seed}'
    return None  # a nested message: filled recursively


def fill(message, seed: int = 1):
    """Set every field (recursively) to a value derived from its position and the seed; return the message."""
    for i, (name, ftype) in enumerate(message.get_fields_and_field_types().items()):
        value = _value(ftype, seed * 31 + i)
        if value is None:
            fill(getattr(message, name), seed * 31 + i)
        else:
            if isinstance(getattr(message, name), array.array):
                value = array.array(getattr(message, name).typecode, value)
            setattr(message, name, value)
    return message


def as_plain(message):
    """The message as nested Python lists/dicts, for comparison."""
    out = {}
    for name in message.get_fields_and_field_types():
        value = getattr(message, name)
        if hasattr(value, 'get_fields_and_field_types'):
            value = as_plain(value)
        elif isinstance(value, (array.array, list, tuple)) or type(value).__name__ == 'ndarray':
            value = [as_plain(v) if hasattr(v, 'get_fields_and_field_types') else v for v in list(value)]
        out[name] = value
    return out


def msg_dir() -> Path:
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory('mb_interfaces'))
