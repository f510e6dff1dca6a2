"""A minimal Foxglove WebSocket client (RFC 6455 over the stdlib), for the live-view tests.

Independent of the server's library on purpose: it speaks the protocol as written
(subprotocol `foxglove.sdk.v1`, JSON `advertise`/`subscribe`, binary message-data frames
with opcode 1: uint32 subscription id, uint64 log time, payload). Loopback only; every wait
is bounded by the socket timeout.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import socket
import struct
import time
from typing import Any

SUBPROTOCOLS = ('foxglove.sdk.v1', 'foxglove.websocket.v1')
MESSAGE_DATA = 0x01  # binary opcode of a message-data frame (server -> client)


class FoxgloveClient:
    """Connect, read the channel advertisements, subscribe, receive message payloads."""

    def __init__(self, port: int, timeout_s: float = 10.0) -> None:
        self.sock = socket.create_connection(('127.0.0.1', port), timeout=timeout_s)
        key = base64.b64encode(os.urandom(16)).decode()
        request = (
            f'GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n'
            f'Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n'
            f'Sec-WebSocket-Version: 13\r\n'
            f'Sec-WebSocket-Protocol: {", ".join(SUBPROTOCOLS)}\r\n\r\n'
        )
        self.sock.sendall(request.encode())
        response = b''
        while b'\r\n\r\n' not in response:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise ConnectionError(f'handshake closed: {response!r}')
            response += chunk
        head, _, self._buffer = response.partition(b'\r\n\r\n')
        if b' 101 ' not in head.split(b'\r\n', 1)[0]:
            raise ConnectionError(f'no upgrade: {head!r}')
        self.channels: dict[str, dict[str, Any]] = {}

    def _read(self, n: int) -> bytes:
        while len(self._buffer) < n:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ConnectionError('connection closed')
            self._buffer += chunk
        data, self._buffer = self._buffer[:n], self._buffer[n:]
        return data

    def frame(self) -> tuple[int, bytes]:
        """The next (opcode, payload) of a whole message (fragments joined)."""
        opcode, payload = None, b''
        while True:
            first, second = self._read(2)
            length = second & 0x7F
            if length == 126:
                (length,) = struct.unpack('>H', self._read(2))
            elif length == 127:
                (length,) = struct.unpack('>Q', self._read(8))
            mask = self._read(4) if second & 0x80 else None
            data = self._read(length)
            if mask is not None:
                data = bytes(b ^ mask[i % 4] for i, b in enumerate(data))
            if first & 0x0F:
                opcode = first & 0x0F
            payload += data
            if first & 0x80:
                return opcode, payload

    def send_json(self, message: dict[str, Any]) -> None:
        """Send one masked text frame (clients must mask)."""
        payload = json.dumps(message).encode()
        mask = os.urandom(4)
        header = bytes([0x81])
        if len(payload) < 126:
            header += bytes([0x80 | len(payload)])
        elif len(payload) < 1 << 16:
            header += bytes([0x80 | 126]) + struct.pack('>H', len(payload))
        else:
            header += bytes([0x80 | 127]) + struct.pack('>Q', len(payload))
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self.sock.sendall(header + mask + masked)

    def wait_for_channel(self, topic: str, timeout_s: float) -> dict[str, Any]:
        """Read text frames until `topic` is advertised; returns its channel."""
        deadline = time.monotonic() + timeout_s
        while topic not in self.channels:
            if time.monotonic() > deadline:
                raise TimeoutError(f'{topic} not advertised; got {sorted(self.channels)}')
            opcode, payload = self.frame()
            if opcode == 0x1:
                message = json.loads(payload)
                if message.get('op') == 'advertise':
                    for channel in message['channels']:
                        self.channels[channel['topic']] = channel
        return self.channels[topic]

    def subscribe(self, channel: dict[str, Any], subscription_id: int) -> None:
        """Subscribe `subscription_id` to a channel."""
        self.send_json(
            {
                'op': 'subscribe',
                'subscriptions': [{'id': subscription_id, 'channelId': channel['id']}],
            }
        )

    def message(self, subscription_id: int, timeout_s: float) -> tuple[int, bytes]:
        """The next (log time ns, payload) of `subscription_id`."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            opcode, payload = self.frame()
            if opcode == 0x2 and payload[0] == MESSAGE_DATA:
                sub, log_time = struct.unpack_from('<IQ', payload, 1)
                if sub == subscription_id:
                    return log_time, payload[13:]
        raise TimeoutError(f'no message for subscription {subscription_id}')

    def close(self) -> None:
        """Send a close frame (masked, no payload) and close the socket."""
        with contextlib.suppress(OSError):  # the server may be gone already
            self.sock.sendall(bytes([0x88, 0x80]) + os.urandom(4))
        self.sock.close()
