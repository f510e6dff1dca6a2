"""The default gait (level posture) walks exactly as before the slope posture existed.

`data/flat_walk_reference.json` was written by this file's `main()` from the gait of commit
70df8bb (before `GaitConfig.posture`): a 12 s flat walk's footholds and ball-centre slips as
exact hex floats, and a SHA-256 of every 100 Hz state. The default `SimWorld` must reproduce
them bit for bit. After an intended change of the default gait, regenerate it with
`python ros2_ws/src/foothold_sim/test/test_default_gait_reference.py --write` and say so.
"""

from __future__ import annotations

import hashlib
import json
import struct
import sys
from pathlib import Path

from foothold_sim.terrain import Terrain
from foothold_sim.world import SimWorld

REFERENCE = Path(__file__).parent / 'data' / 'flat_walk_reference.json'
START = (-1.0, 0.2, 0.1)  # x, y (m), yaw (rad): a yawed start exercises the heading feedback
STAND_S = 2.0
WALK_S = 10.0
COMMAND_MPS = 0.15
STATE_PERIOD_S = 0.01


def flat_walk_trace() -> dict:
    """Footholds (touchdown and lift-off foot-ball centres, hex) and a digest of all states."""
    digest = hashlib.sha256()
    footholds: list[list[str]] = []
    touchdown: list[tuple | None] = [None] * 4
    with SimWorld(Terrain.flat(513)) as world:
        world.reset_robot(*START)
        steps = round(STATE_PERIOD_S / world.config.timestep_s)
        samples = round((STAND_S + WALK_S) / STATE_PERIOD_S)
        for k in range(samples):
            if k * STATE_PERIOD_S >= STAND_S:
                world.set_command(COMMAND_MPS)
            world.step(steps)
            state = world.state()
            values = [
                *state.base_position_m,
                *state.base_orientation_xyzw,
                *state.joint_positions_rad,
                *(v for foot in state.feet for v in foot.foot_position_m),
            ]
            digest.update(struct.pack(f'<{len(values)}d', *values))
            for leg, foot in enumerate(state.feet):
                if foot.in_contact and touchdown[leg] is None:
                    touchdown[leg] = foot.foot_position_m
                elif not foot.in_contact and touchdown[leg] is not None:
                    start, end = touchdown[leg], foot.foot_position_m
                    footholds.append([foot.foot_id, *map(float.hex, (*start, *end))])
                    touchdown[leg] = None
    return {'samples': samples, 'footholds': footholds, 'state_sha256': digest.hexdigest()}


def test_default_flat_walk_is_bit_identical_to_the_recorded_reference():
    reference = json.loads(REFERENCE.read_text())
    trace = flat_walk_trace()
    assert len(reference['footholds']) >= 8  # a walk, not a stand
    assert trace['footholds'] == reference['footholds']
    assert trace['state_sha256'] == reference['state_sha256']


def main(argv: list[str]) -> int:
    """`--write`: record the reference from the gait on the import path."""
    if argv != ['--write']:
        print(f'usage: python {Path(__file__).name} --write', file=sys.stderr)
        return 2
    REFERENCE.parent.mkdir(exist_ok=True)
    REFERENCE.write_text(json.dumps(flat_walk_trace(), indent=1) + '\n')
    print(f'wrote {REFERENCE}')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
