"""The simulations' progress bar of compare, evolve and synth."""

import io
import sys

import pytest

from cwa.commands._progress import simulation_progress


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_terminal_gets_a_bar_of_simulations_that_follows_the_run(monkeypatch):
    screen = _Terminal()
    monkeypatch.setattr(sys, "stderr", screen)
    with simulation_progress("compare") as update:
        assert update is not None
        update(1, 4)
        update(3, 6)  # the plan grew: a searched effect added runs
    shown = screen.getvalue()
    assert "compare" in shown and "3/6" in shown


@pytest.mark.parametrize("quiet, terminal", [(False, False), (True, True)])
def test_no_bar_in_a_log_or_when_quiet(monkeypatch, quiet, terminal):
    screen = _Terminal() if terminal else io.StringIO()
    monkeypatch.setattr(sys, "stderr", screen)
    with simulation_progress("synth", quiet=quiet) as update:
        assert update is None
    assert screen.getvalue() == ""


def test_the_bar_is_closed_when_the_run_fails(monkeypatch):
    screen = _Terminal()
    monkeypatch.setattr(sys, "stderr", screen)
    with pytest.raises(RuntimeError), simulation_progress("evolve") as update:
        update(1, 2)
        raise RuntimeError("simulation failed")
    # closing a bar that is not kept (leave=False) blanks its line and returns to the
    # start, so the error message that follows starts on a clean line
    last = screen.getvalue().split("\r")[-2:]
    assert last[0].strip() == "" and last[1] == ""
