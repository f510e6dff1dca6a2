"""The simulator node's foothold hooks: selection ('nominal' or a ScoreFootholds service),
exploration (a random grid candidate within explore_radius_m) and the swing-target log."""

from __future__ import annotations

from rclpy.node import Node

from foothold_sim.errors import GaitError
from foothold_sim.exploration import Explorer, TargetLog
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


def attach_exploration(
    node: Node, world: SimWorld, selection: str, explore_radius_m: float, seed: int
) -> tuple[Explorer | None, TargetLog]:
    """Explore within `explore_radius_m` (0: not at all) and log every swing's targets.

    GaitError if exploration is asked for together with a scorer: one chooser per swing.
    """
    explorer = None
    if explore_radius_m > 0.0:
        if selection not in ('', NOMINAL):
            raise GaitError(
                f'explore_radius_m {explore_radius_m} with foothold_selection {selection!r}: '
                "exploration replaces the selection; use foothold_selection 'nominal'"
            )
        explorer = Explorer(explore_radius_m, seed)
        node.get_logger().info(f'exploring footholds within {explore_radius_m} m')
    log = TargetLog(explorer if explorer is not None else world.gait.foothold_selector)
    world.gait.foothold_selector = log
    return explorer, log
