"""Bag player node: replays a recorded MCAP on its original topics, with /clock."""

from __future__ import annotations

import importlib
import time

import rclpy
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from foothold_msgs_py.input_checks import bad_start_parameter, start_up_parameter_errors
from foothold_recorder.bag import read_bag
from foothold_recorder.bag_checks import check_rate, playable_topics
from foothold_recorder.errors import BagFormatError
from foothold_recorder.playback import PlaybackClock
from foothold_recorder.topics import RECORDING_QOS

SUBSCRIBER_WAIT_POLL_S = 0.05
ACK_TIMEOUT_S = 30.0


def message_class(type_name: str) -> type:
    """Import the Python class of `pkg/msg/Type`."""
    package, _, name = type_name.partition('/msg/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


class BagPlayerNode(Node):
    """Publishes every message of a bag at its (scaled) recorded time."""

    def __init__(self) -> None:
        super().__init__('bag_player')
        self.declare_parameter(
            'bag', '', ParameterDescriptor(description='Path of the .mcap bag to replay.')
        )
        self.declare_parameter(
            'rate',
            1.0,
            ParameterDescriptor(
                description='Playback rate factor: 1.0 original timing, 0 as fast as the '
                'subscribers take messages (reliable KEEP_ALL, no drops).',
                floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1000.0)],
            ),
        )
        self.declare_parameter(
            'wait_for_subscribers_s',
            10.0,
            ParameterDescriptor(
                description='Wall seconds to wait for a subscriber on every topic before playing.'
            ),
        )
        self.bag = self.get_parameter('bag').value
        if not self.bag:
            raise SystemExit('bag_player: parameter bag is required (-p bag:=run.mcap)')
        try:
            self.rate = check_rate(self.get_parameter('rate').value)
            topics = playable_topics(self.bag)
        except (ValueError, BagFormatError) as err:
            raise SystemExit(f'bag_player: {err}') from None
        self.wait_s = float(self.get_parameter('wait_for_subscribers_s').value)
        self._clock_publisher = self.create_publisher(Clock, '/clock', 10)
        self._topic_publishers = {}
        for topic, type_name in topics.items():
            try:
                cls = message_class(type_name)
            except (ImportError, AttributeError):
                # e.g. /tf (tf2_msgs) where only the PyPI wheels are installed: the bag keeps it
                self.get_logger().warning(
                    f'skipping {topic}: no Python package for {type_name} here '
                    f'(install ros-jazzy-{type_name.split("/")[0].replace("_", "-")})'
                )
                continue
            self._topic_publishers[topic] = self.create_publisher(cls, topic, RECORDING_QOS)

    def wait_for_subscribers(self) -> None:
        """Wait (bounded) until every replayed topic has a subscriber, so none is lost."""
        deadline = time.monotonic() + self.wait_s
        while time.monotonic() < deadline and any(
            p.get_subscription_count() == 0 for p in self._topic_publishers.values()
        ):
            time.sleep(SUBSCRIBER_WAIT_POLL_S)

    def play(self) -> int:
        """Replay the whole bag once; returns the number of messages published."""
        clock = PlaybackClock(self.rate)
        published = 0
        for message in read_bag(self.bag):
            publisher = self._topic_publishers.get(message.topic)
            if publisher is None:  # a topic skipped at start (its message package is missing)
                continue
            delay = clock.delay_s(message.log_time_ns, time.monotonic())
            if delay:
                time.sleep(delay)
            stamp = Clock()
            stamp.clock.sec, stamp.clock.nanosec = divmod(message.log_time_ns, 1_000_000_000)
            self._clock_publisher.publish(stamp)
            publisher.publish(message.data)
            published += 1
        for publisher in self._topic_publishers.values():
            publisher.wait_for_all_acked(rclpy.duration.Duration(seconds=ACK_TIMEOUT_S))
        return published


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    try:
        node = BagPlayerNode()
    except start_up_parameter_errors() as err:
        rclpy.try_shutdown()
        raise bad_start_parameter('bag_player', err) from None
    except SystemExit:
        rclpy.try_shutdown()
        raise
    try:
        node.wait_for_subscribers()
        count = node.play()
        node.get_logger().info(f'replayed {count} messages of {node.bag}')
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except BagFormatError as err:  # damage found mid-bag: what was published stays published
        raise SystemExit(f'bag_player: {err}') from None
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
