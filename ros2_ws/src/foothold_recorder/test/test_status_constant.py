"""The recorder's healthy-state constant is the message's, so a renumbering cannot split them."""

from __future__ import annotations

from foothold_msgs.msg import QuadrupedState
from foothold_recorder.run_session import STATUS_OK


def test_recorder_status_ok_is_the_message_constant() -> None:
    assert STATUS_OK == QuadrupedState.STATUS_OK
