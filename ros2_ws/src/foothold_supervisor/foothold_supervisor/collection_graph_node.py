"""`collection_graph`: simulator, robot supervisor and recorder in ONE process (composition).

The same node classes, topics, services, parameters and files as the three-process graph,
on one rclpy context and one EventsExecutor; DDS delivers between them inside the process.
Parameters go per node on one command line, prefixed with the node name (rcl's
`-p node:name:=value`):

    collection_graph --ros-args -p simulator:terrain_file:=t.png \
        -p robot_supervisor:terrain_file:=t.png -p recorder:output_dir:=recordings

The simulator is stepped by this loop, as its own main() does: one publishing period at a
time, STATES_PER_SPIN periods in a row, then every callback those states caused runs before
the next step (`drain`): the robot supervisor judges them and grants more sim time, the
recorder takes them. While the lockstep gate holds the simulator, the loop only waits for
events, so a grant that arrives through the same executor always gets through.

SIGINT or SIGTERM (the EventsExecutor handles both) shuts the context down: the loop ends,
the recorder closes the run in progress, then every node is destroyed. See
docs/process_supervisor.md ("One process per graph").
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.context import Context
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from foothold_msgs_py.cpu_split import CALLBACKS, MAIN_THREAD, STEPPING, format_cpu_split
from foothold_msgs_py.disk_full import DISK_FULL_EXIT_CODE, is_disk_full
from foothold_msgs_py.input_checks import bad_start_parameter, start_up_parameter_errors
from foothold_recorder.recorder_node import RecorderNode
from foothold_sim.simulator_node import HELD_SPIN_TIMEOUT_S, STATES_PER_SPIN, SimulatorNode
from foothold_supervisor.errors import SupervisorError
from foothold_supervisor.robot_supervisor_node import RobotSupervisorNode

# Wall time one executor wait of a drain may last; a drain ends when its marker task ran,
# so this only bounds a wait for an event that is already queued.
DRAIN_SPIN_TIMEOUT_S = 0.05
SHUTDOWN_REASON = 'shutdown'  # the recorder's stop reason for a run closed at shutdown


class ComposedNodes:
    """The three nodes of one graph, built in one context; destroyed in reverse order."""

    def __init__(self) -> None:
        """Build the simulator, the recorder and the robot supervisor (in this order)."""
        self.simulator: SimulatorNode | None = None
        self.recorder: RecorderNode | None = None
        self.supervisor: RobotSupervisorNode | None = None
        try:
            self.simulator = _built('simulator', SimulatorNode)
            self.recorder = _built('recorder', RecorderNode)
            self.supervisor = _built('robot_supervisor', RobotSupervisorNode)
        except BaseException:
            self.destroy()
            raise

    @property
    def nodes(self) -> list[Node]:
        """Every node built so far."""
        return [n for n in (self.simulator, self.recorder, self.supervisor) if n is not None]

    def close(self) -> None:
        """Let the recorder close the run in progress (kept, or dropped if reproducible)."""
        if self.recorder is not None:
            self.recorder.close(SHUTDOWN_REASON)

    def destroy(self) -> None:
        """Destroy every node (the simulator last: it owns the physics world)."""
        for node in reversed(self.nodes):
            node.destroy_node()
        self.simulator = self.recorder = self.supervisor = None


def _built(name: str, node_class: type[Node]) -> Node:
    """One node, or SystemExit with one line naming the node and what to fix."""
    try:
        return node_class()
    except start_up_parameter_errors() as err:
        raise bad_start_parameter(name, err) from None
    except (SupervisorError, InvalidParameterTypeException, InvalidParameterValueException) as err:
        raise SystemExit(f'{name}: {err}') from None


class StepCpu:
    """CPU seconds of the main thread spent stepping the simulator against all of it."""

    def __init__(self) -> None:
        """Start counting now."""
        self.stepping_s = 0.0
        self._start_s = time.thread_time()

    def step(self, simulator: SimulatorNode) -> int:
        """Advance up to STATES_PER_SPIN publishing periods; how many were stepped."""
        start_s = time.thread_time()
        stepped = 0
        while stepped < STATES_PER_SPIN and simulator.advance():
            stepped += 1
        self.stepping_s += time.thread_time() - start_s
        return stepped

    def summary(self) -> str:
        """One log line: where the main thread's CPU went (the campaign summary shows it)."""
        total_s = time.thread_time() - self._start_s
        return format_cpu_split(
            {MAIN_THREAD: total_s, STEPPING: self.stepping_s, CALLBACKS: total_s - self.stepping_s}
        )


def drain(executor: EventsExecutor, context: Context) -> None:
    """Run every callback queued before this call (and what those queue in turn, first)."""
    ran: list[bool] = []
    executor.create_task(ran.append, True)  # runs after what is queued now (FIFO)
    while not ran and context.ok():
        executor.spin_once(timeout_sec=DRAIN_SPIN_TIMEOUT_S)


def spin_graph(executor: EventsExecutor, simulator: SimulatorNode, context: Context) -> None:
    """Step, drain, repeat, until the context shuts down (SIGINT, SIGTERM)."""
    cpu = StepCpu()
    try:
        while context.ok():
            if simulator.held:
                # Paused or waiting for a grant: only events (grants, services) move on.
                executor.spin_once(timeout_sec=HELD_SPIN_TIMEOUT_S)
                continue
            if cpu.step(simulator):
                drain(executor, context)
    finally:
        simulator.get_logger().info(cpu.summary())


def main(args: list[str] | None = None) -> int:
    """Run the composed graph; 0 after a clean stop, DISK_FULL_EXIT_CODE on a full disk."""
    # The node classes take rclpy's default context, as in their own main().
    rclpy.init(args=args)
    context = rclpy.utilities.get_default_context()
    nodes: ComposedNodes | None = None
    try:
        nodes = ComposedNodes()
        executor = EventsExecutor(context=context)
        for node in nodes.nodes:
            executor.add_node(node)
        assert nodes.simulator is not None
        spin_graph(executor, nodes.simulator, context)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as err:
        if is_disk_full(err):  # any node's file (the status file too): not a crash to retry
            print(f'collection_graph: no space left on the device: {err}', file=sys.stderr)
            return DISK_FULL_EXIT_CODE
        if context.ok():
            raise  # a real failure; after a shutdown signal, publishing just races it
    finally:
        if nodes is not None:
            nodes.close()
            nodes.destroy()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
