"""The ros2msg schema text rosbag2 stores for a type: its .msg plus every nested .msg."""

from __future__ import annotations

import os
import sys
from functools import cache
from pathlib import Path

from foothold_recorder.errors import MessageDefinitionError

PRIMITIVE_TYPES = frozenset(
    {
        'bool',
        'byte',
        'char',
        'float32',
        'float64',
        'int8',
        'uint8',
        'int16',
        'uint16',
        'int32',
        'uint32',
        'int64',
        'uint64',
        'string',
        'wstring',
    }
)
# rosbag2 separates the nested definitions with a line of 80 '=' (see PLATFORM_NOTES).
SEPARATOR = '=' * 80


def _share_directories() -> list[Path]:
    prefixes = os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) + [sys.prefix]
    return [Path(prefix) / 'share' for prefix in prefixes if prefix]


@cache
def msg_text(package: str, name: str) -> str:
    """Return the text of `<package>/msg/<name>.msg` from the ament share directories."""
    for share in _share_directories():
        candidate = share / package / 'msg' / f'{name}.msg'
        if candidate.is_file():
            return candidate.read_text()
    raise MessageDefinitionError(
        f'no definition of {package}/msg/{name} under AMENT_PREFIX_PATH; source env.sh (or '
        'your ROS 2 setup) so the interface packages are found.'
    )


def nested_types(package: str, text: str) -> list[tuple[str, str]]:
    """Return the (package, name) of every non-primitive field type in a .msg text."""
    found = []
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        field_type, _, rest = line.partition(' ')
        if '=' in rest.split(' ', 1)[0] or rest.lstrip().startswith('='):
            continue  # a constant: `type NAME = value`
        base = field_type.split('[', 1)[0].split('<=', 1)[0]
        if base in PRIMITIVE_TYPES:
            continue
        if '/' in base:
            dep_package, _, dep_name = base.rpartition('/')
            found.append((dep_package.split('/')[0], dep_name))
        else:
            found.append((package, base))
    return found


@cache
def message_definition(type_name: str) -> str:
    """Return the schema text of `pkg/msg/Type` as rosbag2 writes it into MCAP."""
    package, _, name = type_name.partition('/msg/')
    if not name:
        raise MessageDefinitionError(f"type {type_name!r} is not of the form 'pkg/msg/Type'")
    parts = [msg_text(package, name)]
    seen: set[tuple[str, str]] = {(package, name)}
    pending = nested_types(package, parts[0])
    while pending:
        dep = pending.pop(0)
        if dep in seen:
            continue
        seen.add(dep)
        text = msg_text(*dep)
        parts.append(f'{SEPARATOR}\nMSG: {dep[0]}/{dep[1]}\n{text}')
        pending.extend(nested_types(dep[0], text))
    return '\n'.join(part.rstrip('\n') for part in parts) + '\n'
