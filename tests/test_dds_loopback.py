"""DDS stays on loopback: a node started with the project's environment binds nothing else."""

from __future__ import annotations

import ipaddress
from pathlib import Path

import psutil
from ros_graph import GraphHarness

from foothold_msgs.msg import QuadrupedState
from foothold_testing.graph_calls import DISCOVERY_TIMEOUT_S, spin_until

STANDIN = Path(__file__).parent / 'standins' / 'state_and_recording_standin.py'
# Messages received before the sockets are judged: by then discovery has matched the
# stand-in's writer with our reader, so every transport it uses is open.
MESSAGES_BEFORE_CHECK = 5


def test_node_sockets_are_bound_to_loopback_only(ros_graph: GraphHarness, ros_node):
    process = ros_graph.start_python('standin', STANDIN)
    psutil_process = psutil.Process(process.pid)
    received: list[QuadrupedState] = []
    ros_node.create_subscription(QuadrupedState, 'quadruped_state', received.append, 10)
    seen = set()

    def data_flows() -> bool:
        """Collect the stand-in's sockets on every poll; done once its data reaches us."""
        seen.update(s.laddr.ip for s in psutil_process.net_connections(kind='inet'))
        return len(received) >= MESSAGES_BEFORE_CHECK

    assert spin_until(ros_node, data_flows, DISCOVERY_TIMEOUT_S), ros_graph.log('standin')

    assert seen, 'the node opened no sockets at all; is it really a DDS participant?'
    addresses = {ipaddress.ip_address(ip) for ip in seen}
    assert all(address.is_loopback for address in addresses), addresses
