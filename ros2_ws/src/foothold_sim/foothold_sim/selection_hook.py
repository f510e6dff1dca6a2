"""The simulator node's foothold-selection hook: 'nominal' or a ScoreFootholds service."""

from __future__ import annotations

from rclpy.node import Node

from foothold_sim.foothold_selection import FootholdSelector
from foothold_sim.scorer_client import ScorerWait
from foothold_sim.world import SimWorld

NOMINAL = 'nominal'


def attach_selection(node: Node, world: SimWorld, selection: str) -> ScorerWait | None:
    """Give the gait a selector that asks `selection` (a service name); None for nominal."""
    if selection in ('', NOMINAL):
        return None
    wait = ScorerWait(selection, context=node.context)
    if not wait.wait_for_service():
        node.get_logger().warning(
            f'scorer service {selection} is not there yet; swings keep '
            'their nominal footholds until it answers'
        )
    world.gait.foothold_selector = FootholdSelector(wait)
    node.get_logger().info(f'footholds chosen by {selection}')
    return wait
