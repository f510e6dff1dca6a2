"""RobotState (plain Python) to the serialized foothold_msgs/QuadrupedState the node publishes.

The node publishes the CDR bytes (rclpy publishes bytes as they are): packing them with
foothold_msgs_py costs ~5 us, building and converting a QuadrupedState object ~200 us.
"""

from __future__ import annotations

from foothold_msgs_py.quadruped_state_cdr import FootView, StateView, encode_quadruped_state
from foothold_sim.state import HealthStatus, RobotState

WORLD_FRAME = 'world'


def sim_stamp(time_s: float) -> tuple[int, int]:
    """(sec, nanosec) of a builtin_interfaces/Time for `time_s` of sim time."""
    return divmod(round(time_s * 1e9), 1_000_000_000)


def to_view(
    state: RobotState,
    sequence: int,
    status: HealthStatus = HealthStatus.OK,
    status_message: str = '',
) -> StateView:
    """The QuadrupedState fields of `state`, stamped with its sim time."""
    sec, nanosec = sim_stamp(state.time_s)
    feet = tuple(
        FootView(
            f.foot_id,
            f.in_contact,
            f.contact_position_m,
            f.foot_position_m,
            f.foot_orientation_xyzw,
            f.contact_force_n,
            f.contact_torque_nm,
        )
        for f in state.feet
    )
    return StateView(
        sec,
        nanosec,
        WORLD_FRAME,
        sequence,
        int(status),
        status_message,
        state.base_position_m,
        state.base_orientation_xyzw,
        state.base_linear_velocity_mps,
        state.base_angular_velocity_radps,
        state.joint_names,
        state.joint_positions_rad,
        state.joint_velocities_radps,
        state.joint_torques_nm,
        feet,
    )


def to_cdr(
    state: RobotState,
    sequence: int,
    status: HealthStatus = HealthStatus.OK,
    status_message: str = '',
) -> bytes:
    """The serialized QuadrupedState of `state`, ready for Publisher.publish."""
    return encode_quadruped_state(to_view(state, sequence, status, status_message))
