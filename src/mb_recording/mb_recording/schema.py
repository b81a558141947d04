"""Message schemas, type hashes and QoS text as rosbag2 (Jazzy, MCAP storage) writes them.

Pure Python, no ROS imports: the interface definitions are read from the ament prefixes named by
``AMENT_PREFIX_PATH`` (``share/<pkg>/msg/<Type>.msg`` and ``.json``), which is where an installed interface
package, a wheel or colcon, puts them.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path

#: Primitive field types of the ``.msg`` language; any other field type is a message dependency.
PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
})

#: The line rosbag2 writes between concatenated definitions.
DEFINITION_SEPARATOR = "=" * 80

# A field's type at the start of a line, as rosbag2's dependency scan reads it: "pkg/Type[] name" -> "pkg/Type".
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_ROS_NAME = r"[a-zA-Z][a-zA-Z0-9_]*"
_TYPE_NAME = re.compile(rf"^({_ROS_NAME})/(?:({_ROS_NAME})/)?({_ROS_NAME})$")

#: rmw's infinite duration (RMW_DURATION_INFINITE) in nanoseconds.
DURATION_INFINITE_NS = 9223372036854775807


class InterfaceNotFoundError(LookupError):
    """An interface type could not be found in any ament prefix."""


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """Split ``pkg/msg/Type`` or ``pkg/Type`` into (package, interface folder, type).

    Raises
    ------
    ValueError
        When the name is not of either form.
    """
    match = _TYPE_NAME.match(type_name)
    if not match:
        raise ValueError(f"type name {type_name!r} is not of the form 'pkg/msg/Type' or 'pkg/Type'")
    package, folder, name = match.groups()
    return package, folder or "msg", name


def ament_prefixes(environ: dict[str, str] | None = None) -> list[Path]:
    """The ament prefixes named by ``AMENT_PREFIX_PATH``, in search order.

    Raises
    ------
    InterfaceNotFoundError
        When the variable is unset or empty.
    """
    value = (os.environ if environ is None else environ).get("AMENT_PREFIX_PATH", "")
    prefixes = [Path(p) for p in value.split(os.pathsep) if p]
    if not prefixes:
        raise InterfaceNotFoundError("AMENT_PREFIX_PATH is unset or empty: no ament prefix to read interfaces from")
    return prefixes


def interface_file(type_name: str, suffix: str, prefixes: list[Path] | None = None) -> Path:
    """Path of ``share/<pkg>/<folder>/<Type><suffix>`` in the first prefix that has it.

    Raises
    ------
    InterfaceNotFoundError
        When no prefix holds the file.
    """
    package, folder, name = split_type_name(type_name)
    searched = ament_prefixes() if prefixes is None else prefixes
    for prefix in searched:
        path = prefix / "share" / package / folder / f"{name}{suffix}"
        if path.is_file():
            return path
    raise InterfaceNotFoundError(
        f"no {package}/{folder}/{name}{suffix} under share/ of any ament prefix ({', '.join(map(str, searched))})")


def msg_dependencies(text: str, package: str) -> list[str]:
    """Message types a ``.msg`` text refers to, as written (``pkg/Type``), sorted bytewise, each once.

    A bare ``Type`` refers to the same package, as in rosbag2: it becomes ``<package>/Type``.
    """
    found = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in PRIMITIVE_TYPES:
            continue
        found.add(field_type if "/" in field_type else f"{package}/{field_type}")
    return sorted(found)


def message_definition(type_name: str, prefixes: list[Path] | None = None) -> str:
    """The ``ros2msg`` schema text rosbag2 stores for a message type.

    The root ``.msg`` file verbatim, then every dependency once, depth first, in sorted order at each level;
    each preceded by a newline, a line of 80 ``=``, and ``MSG: pkg/Type`` (the name as the referring field
    spells it).

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` (or ``pkg/Type``).
    prefixes : list of Path, optional
        Ament prefixes to search; default from ``AMENT_PREFIX_PATH``.
    """
    seen: set[str] = set()

    def expand(name: str, depth: int) -> str:
        if depth == 0:
            raise RecursionError(f"message definition of {type_name} nests deeper than 50 levels")
        text = interface_file(name, ".msg", prefixes).read_text()
        package = split_type_name(name)[0]
        for dependency in msg_dependencies(text, package):
            if dependency in seen:
                continue
            seen.add(dependency)
            text += f"\n{DEFINITION_SEPARATOR}\nMSG: {dependency}\n" + expand(dependency, depth - 1)
        return text

    return expand(type_name, 50)


def type_hash(type_name: str, prefixes: list[Path] | None = None) -> str:
    """The type description hash (``RIHS01_...``) the interface generators wrote for a type."""
    path = interface_file(type_name, ".json", prefixes)
    return json.loads(path.read_text())["type_hashes"][0]["hash_string"]


@dataclass(frozen=True)
class QosProfile:
    """A QoS profile in rosbag2's terms (version 9 metadata: policies as lower-case names).

    Durations are in nanoseconds; ``DURATION_INFINITE_NS`` is rmw's "infinite".
    """

    history: str = "keep_last"
    depth: int = 10
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline_ns: int = DURATION_INFINITE_NS
    lifespan_ns: int = DURATION_INFINITE_NS
    liveliness: str = "automatic"
    liveliness_lease_duration_ns: int = DURATION_INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def to_dict(self) -> dict:
        """The profile as rosbag2's YAML encoder lays it out (same keys, same order)."""
        def duration(ns: int) -> dict:
            return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}
        return {
            "history": self.history,
            "depth": self.depth,
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": duration(self.deadline_ns),
            "lifespan": duration(self.lifespan_ns),
            "liveliness": self.liveliness,
            "liveliness_lease_duration": duration(self.liveliness_lease_duration_ns),
            "avoid_ros_namespace_conventions": self.avoid_ros_namespace_conventions,
        }

    @classmethod
    def from_dict(cls, item: dict) -> "QosProfile":
        """Inverse of :meth:`to_dict`."""
        def ns(d: dict) -> int:
            return int(d["sec"]) * 1_000_000_000 + int(d["nsec"])
        return cls(
            history=str(item["history"]), depth=int(item["depth"]), reliability=str(item["reliability"]),
            durability=str(item["durability"]), deadline_ns=ns(item["deadline"]), lifespan_ns=ns(item["lifespan"]),
            liveliness=str(item["liveliness"]),
            liveliness_lease_duration_ns=ns(item["liveliness_lease_duration"]),
            avoid_ros_namespace_conventions=bool(item["avoid_ros_namespace_conventions"]),
        )


def offered_qos_profiles_yaml(profiles: list[QosProfile]) -> str:
    """The ``offered_qos_profiles`` channel metadata string, laid out as yaml-cpp's ``Dump`` writes it."""
    if not profiles:
        return ""
    lines = []
    for profile in profiles:
        first = True
        for key, value in profile.to_dict().items():
            lead = "- " if first else "  "
            first = False
            if isinstance(value, dict):
                lines.append(f"{lead}{key}:")
                lines.extend(f"    {k}: {v}" for k, v in value.items())
            else:
                text = ("true" if value else "false") if isinstance(value, bool) else value
                lines.append(f"{lead}{key}: {text}")
    return "\n".join(lines)
