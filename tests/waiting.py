"""Waiting on conditions, never for a fixed time: the one polling loop of the test suite."""

import time

POLL_S = 0.02


def holds_within(predicate, timeout: float, poll_s: float = POLL_S):
    """predicate()'s first truthy value within `timeout` s (checked once more at the end),
    else its last (falsy) value.
    """
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value or time.monotonic() >= deadline:
            return value
        time.sleep(poll_s)


def wait_until(predicate, timeout: float, what, poll_s: float = POLL_S):
    """predicate()'s first truthy value; AssertionError naming `what` (a string, or a
    callable giving one, e.g. the state seen) after `timeout` s without it.
    """
    value = holds_within(predicate, timeout, poll_s)
    if not value:
        text = what() if callable(what) else what
        raise AssertionError(f"timed out after {timeout:g} s waiting for {text}")
    return value


def wait_quiet(count, quiet_s: float, timeout: float, what):
    """Until count() has not changed for `quiet_s` s (what was in flight has arrived);
    AssertionError naming `what` if it keeps changing for `timeout` s.
    """
    seen = [count(), time.monotonic()]

    def quiet():
        now, n = time.monotonic(), count()
        if n != seen[0]:
            seen[:] = [n, now]
        return now - seen[1] >= quiet_s

    wait_until(quiet, timeout, what)
