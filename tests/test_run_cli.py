"""How every CLI ends (seat_common.cli.run_cli): one line and an exit code."""

import os
import signal

import pytest

from seat_common.cli import run_cli

pytestmark = pytest.mark.unit


def raising(exc):
    def work():
        raise exc

    return work


@pytest.mark.parametrize(
    "exc,rc,line",
    [
        (ValueError("bad\nvalue"), 1, "prog: error: bad value"),
        (
            FileNotFoundError(2, "No such file or directory", "/x/y"),
            1,
            "prog: error: No such file or directory: '/x/y'",
        ),
        (RuntimeError("boom"), 1, "prog: error: unexpected RuntimeError: boom"),
        (KeyboardInterrupt(), 130, "prog: interrupted, nothing written"),
    ],
)
def test_failures_are_one_line_with_an_exit_code(capsys, exc, rc, line):
    cleaned = []
    assert run_cli("prog", raising(exc), (ValueError, OSError), lambda: cleaned.append(1)) == (
        rc,
        None,
    )
    assert capsys.readouterr().err.splitlines() == [line]
    assert cleaned == [1]


def test_success_returns_the_result_and_sigterm_interrupts(capsys):
    before = signal.getsignal(signal.SIGTERM)
    assert run_cli("prog", lambda: 42, (ValueError,)) == (0, 42)

    def terminated():
        os.kill(os.getpid(), signal.SIGTERM)
        signal.pause()  # not reached: the handler raises KeyboardInterrupt

    assert run_cli("prog", terminated, (ValueError,)) == (130, None)
    assert capsys.readouterr().err.strip() == "prog: interrupted, nothing written"
    assert signal.getsignal(signal.SIGTERM) == before
    with pytest.raises(SystemExit):
        run_cli("prog", raising(SystemExit(2)), (ValueError,))
