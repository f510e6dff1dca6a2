"""Live touchdown counting for the status file."""

from __future__ import annotations

from foothold_supervisor.touchdowns import TouchdownCounter


def test_counts_air_to_contact_transitions_only():
    counter = TouchdownCounter()
    for contacts in [
        (True, True, True, True),
        (True, False, True, True),
        (True, False, True, True),
        (True, True, True, True),
        (False, True, True, True),
        (True, True, True, True),
    ]:
        counter.update(contacts)
    assert counter.count == 2  # the first sample's stance feet are not new touchdowns


def test_reset_forgets_the_previous_run():
    counter = TouchdownCounter()
    counter.update((False, True, True, True))
    counter.update((True, True, True, True))
    counter.reset()
    counter.update((True, True, True, True))
    assert counter.count == 0
