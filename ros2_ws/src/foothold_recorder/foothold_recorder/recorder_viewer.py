"""The recorder's side of the viewer topics: what it keeps between runs, and each run's scene.

The URDF comes from the simulator's latched /robot_description (the recorder imports
nothing of the simulator's robot); the terrain heights from `<terrain_dir>/<id>.png`, loaded
once per terrain; the scores from the scorer's /foothold_scores. Each run's ViewerScene
writes into the run's bag, registering a viewer topic when its first message comes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from foothold_recorder.bag import BagWriter
from foothold_recorder.errors import RobotDescriptionError
from foothold_recorder.viewer_cdr import deserialize
from foothold_recorder.viewer_messages import STRING_TYPE, viewer_topics
from foothold_recorder.viewer_topics import TerrainWindow, ViewerConfig, ViewerScene


def bag_sink(bag: BagWriter):
    """A ViewerScene sink writing into `bag` (each viewer topic registered on first use)."""
    topics = viewer_topics()

    def write(topic: str, data: bytes, log_ns: int) -> None:
        if not bag.has_topic(topic):
            bag.add_topic(topics[topic])
        bag.write(topic, data, log_ns)

    return write


def load_terrain_window(terrain_png: Path, config: ViewerConfig) -> TerrainWindow:
    """The terrain window of a terrain file (foothold_sim's reader: the same heights the
    simulator steps on). Raises the reader's errors (FootholdSimError, OSError)."""
    from foothold_sim.terrain import load_terrain  # plain numpy/OpenCV, no physics

    return TerrainWindow(load_terrain(terrain_png), config)


class RecorderViewer:
    """The URDF and terrain the recorder's runs show; `scene(bag, ...)` per run."""

    def __init__(self, config: ViewerConfig | None = None) -> None:
        self.config = config or ViewerConfig()
        self.robot_description: str | None = None
        self._terrain_key: tuple | None = None
        self._terrain: TerrainWindow | None = None
        self.problems: list[str] = []  # what could not be shown, for the node's log

    def on_robot_description(self, data: bytes) -> str | None:
        """Keep the latched URDF (CDR std_msgs/String); a problem line if it is unusable."""
        try:
            text = deserialize(data, STRING_TYPE).data
        except Exception as err:  # any decode failure: the message is bad
            return f'/robot_description is not a std_msgs/String ({err}); /tf keeps the feet only'
        self.robot_description = text
        return None

    def terrain(self, terrain_dir: Path | None, terrain_id: str, binding: Any) -> Any:
        """The terrain window of this run, loaded once per terrain; None if not known."""
        if terrain_dir is None:
            return None
        key = (str(terrain_dir), terrain_id, repr(binding))
        if key != self._terrain_key:
            self._terrain_key, self._terrain = key, None
            try:
                self._terrain = load_terrain_window(
                    Path(terrain_dir) / f'{terrain_id}.png', self.config
                )
            except Exception as err:  # no cloud is better than no run
                self.problems.append(f'terrain {terrain_id}: no /terrain cloud ({err})')
        return self._terrain

    def scene(
        self, bag: BagWriter, terrain_dir: Path | None, terrain_id: str, binding: Any
    ) -> ViewerScene:
        """A new run's scene, writing into its bag."""
        scene = ViewerScene(
            bag_sink(bag), self.config, self.terrain(terrain_dir, terrain_id, binding)
        )
        self.update(scene)
        return scene

    def update(self, scene: ViewerScene) -> None:
        """Give a running scene the latest URDF."""
        if self.robot_description is None:
            return
        try:
            scene.set_robot_description(self.robot_description)
        except RobotDescriptionError as err:
            self.problems.append(f'{err}; /tf keeps the feet only')
            self.robot_description = None
