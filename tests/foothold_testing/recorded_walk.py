"""A real PyBullet walk recorded the way the recorder node records it (its 100 Hz states)."""

from __future__ import annotations

from collections.abc import Sequence

from foothold_sim.state_message import to_view

RECORD_EVERY_STEPS = 4  # 100 Hz of sim time, the simulator node's state rate
SETTLE_STEPS = 200


def record_walk(
    world,
    recorders: Sequence,
    start: tuple[float, float, float],
    walk_s: float,
    speed_mps: float,
) -> None:
    """Stand, then walk `walk_s` at `speed_mps` from start (x, y, yaw), adding every state to
    each RunRecorder of `recorders` (the caller finishes them)."""
    world.reset_robot(*start)
    world.set_command(0.0)
    world.step(SETTLE_STEPS)
    world.set_command(speed_mps)
    for sequence in range(int(walk_s / world.config.timestep_s / RECORD_EVERY_STEPS)):
        world.step(RECORD_EVERY_STEPS)
        view = to_view(world.state(), sequence)
        for recorder in recorders:
            recorder.add_sample(
                view.stamp_s,
                view.position,
                view.orientation,
                view.linear_velocity,
                view.angular_velocity,
                speed_mps,
                0.0,
                view.feet,
            )
