"""How every CLI ends (seat_common.cli.run_cli): one line and an exit code."""

import os
import signal

import pytest

from seat_common.cli import CliParser, add_number, run_cli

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


def test_numeric_options_state_unit_range_default_and_refuse_out_of_range(capsys):
    p = CliParser(prog="prog")
    add_number(p, ("-r", "--rate"), "%", 0, "a rate", strict=True, default=10.0)
    add_number(p, "--depth", "-", 1, "a depth", integer=True, default=5)
    add_number(p, "--clock", "Hz", 0, "a clock", nargs="?", const=40.0)
    text = " ".join(p.format_help().split())
    assert "-r PCT, --rate PCT a rate [%] (> 0; default 10)" in text
    assert "--depth N a depth [-] (>= 1; default 5)" in text
    assert "--clock [HZ] a clock [Hz] (>= 0; 40 without a value)" in text
    args = p.parse_args(["-r", "2.5", "--depth", "3", "--clock"])
    assert (args.rate, args.depth, args.clock) == (2.5, 3, 40.0)
    for argv, reason in [
        (["--rate", "0"], "must be > 0, got 0"),
        (["--rate", "nan"], "must be > 0, got nan"),
        (["--depth", "1.5"], "not an integer: '1.5'"),
        (["--depth", "0"], "must be >= 1, got 0"),
    ]:
        with pytest.raises(SystemExit) as exit_info:
            p.parse_args(argv)
        assert exit_info.value.code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and reason in err, err
