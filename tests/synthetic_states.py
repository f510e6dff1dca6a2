"""Hand-made QuadrupedState streams with known footholds, for recorder and playback tests."""

from __future__ import annotations

from foothold_msgs.msg import QuadrupedState

FOOT_IDS = ('LF', 'RF', 'LH', 'RH')
CRAWL_ORDER = ('RF', 'LH', 'LF', 'RH')  # thesis 3.1.1
FOOT_RADIUS_M = 0.025


def crawl_states(
    n_cycles: int = 3, steps_per_phase: int = 20, rate_hz: float = 100.0
) -> list[QuadrupedState]:
    """A crawl where one foot at a time swings for a phase; stance feet slip 1 mm per sample."""
    states = []
    sequence = 0
    for cycle in range(n_cycles):
        for swing_foot in CRAWL_ORDER:
            for step in range(steps_per_phase):
                sequence += 1
                t_ns = int(sequence * 1e9 / rate_hz)
                msg = QuadrupedState()
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
                msg.header.frame_id = 'world'
                msg.sequence = sequence
                msg.body_pose.position.x = 0.001 * sequence
                msg.body_pose.position.z = 0.45
                msg.joint_names = [f'{f}_{j}' for f in FOOT_IDS for j in ('HAA', 'HFE', 'KFE')]
                msg.joint_positions = [0.0] * 12
                msg.joint_velocities = [0.0] * 12
                msg.joint_efforts = [0.0] * 12
                for i, (foot, foot_id) in enumerate(zip(msg.feet, FOOT_IDS)):
                    foot.foot_id = foot_id
                    foot.in_contact = foot_id != swing_foot
                    foot.contact_position.x = 0.3 * i + 0.001 * step
                    foot.contact_position.y = 0.1 * cycle
                    foot.foot_position.x = foot.contact_position.x  # ball centre above it
                    foot.foot_position.y = foot.contact_position.y
                    foot.foot_position.z = FOOT_RADIUS_M
                    foot.contact_force.z = 55.0
                states.append(msg)
    return states
