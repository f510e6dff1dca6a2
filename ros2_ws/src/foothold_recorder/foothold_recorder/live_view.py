"""The live view: the viewer scene served to Foxglove over its WebSocket protocol.

`foxglove-sdk` (Foxglove's own Python SDK) runs the server; each viewer topic is a channel of
CDR messages with its ros2msg schema, as in the bags, so Foxglove decodes both alike. The
server binds 127.0.0.1 only. Latched content (the URDF, the terrain window, the score grid,
every foothold marker) is sent again to a client when it subscribes, as transient-local
topics would be.

The footholds come from a RunRecorder fed with every state; it is renewed every
`segment_samples` states so the live view's memory stays bounded, and when sim time goes back
(a new simulator on the domain); marker ids go on.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

import foxglove
from foxglove.websocket import ServerListener

from foothold_recorder.errors import ViewerError
from foothold_recorder.recording import RunRecorder
from foothold_recorder.run_session import STATUS_OK, add_raw_state, read_recorded_state
from foothold_recorder.viewer_cdr import message_definition
from foothold_recorder.viewer_messages import (
    FOOTHOLDS_TOPIC,
    ROBOT_DESCRIPTION_TOPIC,
    SCORES_TOPIC,
    TERRAIN_TOPIC,
    VIEWER_TOPICS,
)
from foothold_recorder.viewer_topics import TerrainWindow, ViewerConfig, ViewerScene

LIVE_HOST = '127.0.0.1'  # never another interface: the live view is for this machine
DEFAULT_PORT = 8765  # Foxglove's default connection string ws://localhost:8765
SERVER_NAME = 'foothold'
LATCHED_TOPICS = (ROBOT_DESCRIPTION_TOPIC, TERRAIN_TOPIC, SCORES_TOPIC)
SEGMENT_SAMPLES = 30_000  # 5 min of states at 100 Hz: ~4 MB of RunRecorder rows
MAX_REPLAYED_MARKERS = 2_000  # the latest footholds a new client gets


@dataclass(frozen=True)
class LiveViewConfig:
    """Where the live view listens and what it shows."""

    port: int = DEFAULT_PORT  # 0: any free port (see LiveView.port)
    segment_samples: int = SEGMENT_SAMPLES
    scene: ViewerConfig = ViewerConfig()


class LiveView:
    """A Foxglove WebSocket server fed with states; `close()` stops it."""

    def __init__(self, config: LiveViewConfig, terrain: TerrainWindow | None = None) -> None:
        self.config = config
        self._context = foxglove.Context()
        self._channels: dict[str, Any] = {}
        self._latched: dict[str, bytes] = {}
        self._markers: dict[int, bytes] = {}
        self._lock = threading.Lock()  # the server's thread replays what node callbacks log
        try:
            self._server = foxglove.start_server(
                name=SERVER_NAME,
                host=LIVE_HOST,
                port=config.port,
                context=self._context,
                server_listener=_Replay(self),
            )
        except Exception as err:  # the SDK raises its own error types for a busy port
            raise ViewerError(
                f'live view: cannot listen on {LIVE_HOST}:{config.port} ({err}); choose another '
                'port (-p port:=...)'
            ) from err
        self._terrain = terrain
        self._marker_offset = 0
        self._last_stamp_ns: int | None = None
        # Every channel from the start: a client then gets them all with its first frames. A
        # channel made while a client is connected is advertised to it at once, but a
        # subscription sent right back can reach the server before the channel is known to it.
        for topic in VIEWER_TOPICS:
            self._channel(topic)
        self._new_segment()

    @property
    def port(self) -> int:
        """The port the server listens on."""
        return int(self._server.port)

    def _new_segment(self) -> None:
        previous = getattr(self, 'recorder', None)
        if previous is not None:
            self._marker_offset += previous.footholds_started
        self.recorder = RunRecorder('live', 'live')
        scene = getattr(self, 'scene', None)
        description = None if scene is None else scene.robot_description
        self.scene = ViewerScene(self._log, self.config.scene, self._terrain, self._marker_offset)
        if description is not None:
            self.scene.set_robot_description(description)

    def on_robot_description(self, urdf_text: str) -> None:
        """Show this URDF (RobotDescriptionError if it is not one)."""
        self.scene.set_robot_description(urdf_text)

    def on_scores(self, grid_cdr: bytes) -> None:
        """The scorer's latest grid."""
        self.scene.set_scores(grid_cdr)

    def on_state(self, data: bytes) -> None:
        """One serialized QuadrupedState (StateDecodeError if it is not one)."""
        state = read_recorded_state(data)
        if state.status != STATUS_OK:
            return
        went_back = self._last_stamp_ns is not None and state.stamp_ns < self._last_stamp_ns
        self._last_stamp_ns = state.stamp_ns
        # Sim time going back is a new simulator (a graph restarted): a new segment shows it.
        if went_back or self.recorder.n_samples >= self.config.segment_samples:
            self._new_segment()
        before = self.recorder.n_samples
        add_raw_state(self.recorder, state, (0.0, 0.0))
        if self.recorder.n_samples > before:  # a later state than the last one
            self.scene.on_state(data, state.stamp_ns, self.recorder)

    def _channel(self, topic: str) -> Any:
        channel = self._channels.get(topic)
        if channel is None:
            info = VIEWER_TOPICS[topic]
            schema = foxglove.Schema(
                name=info.type_name,
                encoding='ros2msg',
                data=message_definition(info.type_name).encode(),
            )
            channel = foxglove.Channel(
                topic, schema=schema, message_encoding='cdr', context=self._context
            )
            self._channels[topic] = channel
        return channel

    def _log(self, topic: str, data: bytes, log_ns: int) -> None:
        with self._lock:
            channel = self._channel(topic)
            if topic in LATCHED_TOPICS:
                self._latched[topic] = data
            elif topic == FOOTHOLDS_TOPIC:
                marker_id = len(self._markers)  # the replay keeps the latest colours
                self._markers[marker_id] = data
                if len(self._markers) > MAX_REPLAYED_MARKERS:
                    self._markers.pop(next(iter(self._markers)))
        channel.log(data, log_time=log_ns)

    def replay(self, topic: str) -> None:
        """Send the latched messages of `topic` again (a client just subscribed to it)."""
        with self._lock:
            channel = self._channels.get(topic)
            messages = (
                list(self._markers.values())
                if topic == FOOTHOLDS_TOPIC
                else [self._latched[topic]]
                if topic in self._latched
                else []
            )
        for data in messages:
            channel.log(data)

    def close(self) -> None:
        """Stop the server (idempotent)."""
        server, self._server = getattr(self, '_server', None), None
        if server is not None:
            server.stop()


class _Replay(ServerListener):
    """A new subscriber gets the latched messages (the other callbacks do nothing)."""

    def __init__(self, view: LiveView) -> None:
        self._view = view

    def on_subscribe(self, client: Any, channel: Any) -> None:
        self._view.replay(channel.topic)
