"""DDS stays on loopback: a node started with the project's environment binds nothing else."""

from __future__ import annotations

import ipaddress
import time
from pathlib import Path

import psutil
from ros_graph import GraphHarness

STANDIN = Path(__file__).parent / 'standins' / 'state_and_recording_standin.py'
SETTLE_S = 3.0


def test_node_sockets_are_bound_to_loopback_only(ros_graph: GraphHarness, ros_node):
    process = ros_graph.start_python('standin', STANDIN)
    deadline = time.monotonic() + 20.0
    while 'standin' not in ros_node.get_node_names() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert 'standin' in ros_node.get_node_names(), ros_graph.log('standin')
    time.sleep(SETTLE_S)  # let discovery open every socket it is going to open

    sockets = psutil.Process(process.pid).net_connections(kind='inet')
    assert sockets, 'the node opened no sockets at all; is it really a DDS participant?'
    addresses = {ipaddress.ip_address(s.laddr.ip) for s in sockets}
    assert all(address.is_loopback for address in addresses), addresses
