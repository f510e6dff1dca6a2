"""The joint tree of a URDF and its link transforms for given joint positions.

What robot_state_publisher computes for /tf, so a bag carries the transform of every link and
a viewer draws the robot from /robot_description without any node running. Plain Python
(no numpy): a dozen small quaternion products per state are cheaper as floats than as arrays.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from foothold_recorder.errors import RobotDescriptionError

Vector = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]  # x, y, z, w
IDENTITY: Quaternion = (0.0, 0.0, 0.0, 1.0)
MOVING_TYPES = ('revolute', 'continuous', 'prismatic')
KNOWN_TYPES = (*MOVING_TYPES, 'fixed')


def quaternion_multiply(a: Quaternion, b: Quaternion) -> Quaternion:
    """The rotation a then b (Hamilton product a * b), x, y, z, w."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def rotate(q: Quaternion, v: Vector) -> Vector:
    """v rotated by the unit quaternion q."""
    x, y, z, w = q
    # v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
    cx, cy, cz = y * v[2] - z * v[1], z * v[0] - x * v[2], x * v[1] - y * v[0]
    return (
        v[0] + 2.0 * (w * cx + y * cz - z * cy),
        v[1] + 2.0 * (w * cy + z * cx - x * cz),
        v[2] + 2.0 * (w * cz + x * cy - y * cx),
    )


def rpy_quaternion(roll: float, pitch: float, yaw: float) -> Quaternion:
    """URDF's fixed-axis roll, pitch, yaw (about x, then y, then z) as a quaternion."""
    cr, sr = math.cos(roll / 2.0), math.sin(roll / 2.0)
    cp, sp = math.cos(pitch / 2.0), math.sin(pitch / 2.0)
    cy, sy = math.cos(yaw / 2.0), math.sin(yaw / 2.0)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


@dataclass(frozen=True)
class UrdfJoint:
    """One URDF joint: its links, its origin in the parent link, and its unit axis."""

    name: str
    kind: str
    parent: str
    child: str
    origin_xyz: Vector
    origin_rotation: Quaternion
    axis: Vector


def _floats(text: str | None, default: Vector, where: str) -> Vector:
    if text is None:
        return default
    try:
        values = tuple(float(v) for v in text.split())
    except ValueError as err:
        raise RobotDescriptionError(f'{where}: {text!r} is not three numbers') from err
    if len(values) != 3:
        raise RobotDescriptionError(f'{where}: {text!r} is not three numbers')
    return values  # type: ignore[return-value]


def _joint(element: ElementTree.Element) -> UrdfJoint:
    name = element.get('name', '')
    kind = element.get('type', '')
    if kind not in KNOWN_TYPES:
        raise RobotDescriptionError(f'joint {name!r}: type {kind!r} is not one of {KNOWN_TYPES}')
    parent, child = element.find('parent'), element.find('child')
    if parent is None or child is None or not parent.get('link') or not child.get('link'):
        raise RobotDescriptionError(f'joint {name!r} names no parent or child link')
    origin = element.find('origin')
    xyz = _floats(None if origin is None else origin.get('xyz'), (0.0, 0.0, 0.0), name)
    rpy = _floats(None if origin is None else origin.get('rpy'), (0.0, 0.0, 0.0), name)
    axis_element = element.find('axis')
    axis = _floats(
        None if axis_element is None else axis_element.get('xyz'), (1.0, 0.0, 0.0), name
    )
    norm = math.hypot(*axis)
    if kind in MOVING_TYPES and norm == 0.0:
        raise RobotDescriptionError(f'joint {name!r}: zero axis')
    return UrdfJoint(
        name,
        kind,
        parent.get('link'),
        child.get('link'),
        xyz,
        rpy_quaternion(*rpy),
        tuple(a / norm for a in axis) if norm else axis,  # type: ignore[arg-type]
    )


@dataclass(frozen=True)
class LinkTransform:
    """The pose of `child` in `parent` (what one TransformStamped of /tf carries)."""

    parent: str
    child: str
    translation: Vector
    rotation: Quaternion


class UrdfTree:
    """The joints of a URDF, parents first; `transforms(positions)` gives each link's pose."""

    def __init__(self, urdf_text: str) -> None:
        try:
            root = ElementTree.fromstring(urdf_text)
        except ElementTree.ParseError as err:
            raise RobotDescriptionError(f'the robot description is not XML: {err}') from err
        if root.tag != 'robot':
            raise RobotDescriptionError(f'the robot description is <{root.tag}>, not <robot>')
        links = [link.get('name', '') for link in root.findall('link')]
        joints = [_joint(element) for element in root.findall('joint')]
        children = {joint.child for joint in joints}
        roots = [link for link in links if link not in children]
        if len(roots) != 1:
            raise RobotDescriptionError(
                f'the robot description has {len(roots)} root links ({", ".join(roots)}); '
                'a robot is one tree'
            )
        self.name = root.get('name', '')
        self.root_link = roots[0]
        self.links = tuple(links)
        self.joints = tuple(_ordered(joints, self.root_link))
        self._edges = tuple((joint.parent, joint.child) for joint in self.joints)
        self._poses = tuple((joint.name, _pose_function(joint)) for joint in self.joints)

    @property
    def edges(self) -> tuple[tuple[str, str], ...]:
        """(parent, child) link of every joint, in the order of `poses`."""
        return self._edges

    def poses(self, positions: Mapping[str, float]) -> list[tuple[Vector, Quaternion]]:
        """(translation, rotation) of each joint's child in its parent at `positions` (rad or
        m by joint name; absent joints at 0), in the order of `edges`."""
        return [pose(positions.get(name, 0.0)) for name, pose in self._poses]

    def transforms(self, positions: Mapping[str, float]) -> list[LinkTransform]:
        """`poses` with the link names: parent -> child of every joint."""
        return [
            LinkTransform(parent, child, translation, rotation)
            for (parent, child), (translation, rotation) in zip(self.edges, self.poses(positions))
        ]


def _pose_function(joint: UrdfJoint) -> Callable[[float], tuple[Vector, Quaternion]]:
    """The child's pose in the parent as a function of the joint position (rad or m)."""
    translation, rotation, (ax, ay, az) = joint.origin_xyz, joint.origin_rotation, joint.axis
    if joint.kind == 'fixed':
        return lambda q: (translation, rotation)
    if joint.kind == 'prismatic':

        def slide(q: float) -> tuple[Vector, Quaternion]:
            sx, sy, sz = rotate(rotation, (ax * q, ay * q, az * q))
            return (translation[0] + sx, translation[1] + sy, translation[2] + sz), rotation

        return slide
    if rotation == IDENTITY:  # the common case: an origin without rpy

        def turn(q: float) -> tuple[Vector, Quaternion]:
            s = math.sin(0.5 * q)
            return translation, (ax * s, ay * s, az * s, math.cos(0.5 * q))

        return turn

    def turn_rotated(q: float) -> tuple[Vector, Quaternion]:
        s = math.sin(0.5 * q)
        return translation, quaternion_multiply(
            rotation, (ax * s, ay * s, az * s, math.cos(0.5 * q))
        )

    return turn_rotated


def _ordered(joints: list[UrdfJoint], root_link: str) -> list[UrdfJoint]:
    """Joints in breadth-first order from the root link (a parent before its children)."""
    by_parent: dict[str, list[UrdfJoint]] = {}
    for joint in joints:
        by_parent.setdefault(joint.parent, []).append(joint)
    ordered, pending = [], [root_link]
    while pending:
        link = pending.pop(0)
        for joint in by_parent.get(link, []):
            ordered.append(joint)
            pending.append(joint.child)
    if len(ordered) != len(joints):
        raise RobotDescriptionError('the robot description has joints outside the link tree')
    return ordered


def compose(
    outer: tuple[Vector, Quaternion], inner: tuple[Vector, Quaternion]
) -> tuple[Vector, Quaternion]:
    """Pose `inner` (given in the frame of `outer`) expressed in the frame `outer` is in."""
    (t1, q1), (t2, q2) = outer, inner
    moved = rotate(q1, t2)
    return (
        (t1[0] + moved[0], t1[1] + moved[1], t1[2] + moved[2]),
        quaternion_multiply(q1, q2),
    )
