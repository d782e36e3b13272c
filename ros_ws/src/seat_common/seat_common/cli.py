"""What every seatvib CLI shares (no rclpy): a parser whose errors are one line and exit 2,
`CliError`, outputs written all or nothing (`StagedOutputs`), and `run_cli`, how a CLI ends:
one line on stderr and exit 1 for an error, 130 for Ctrl-C or SIGTERM.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import shutil
import signal
import sys
import tempfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import TypeVar

T = TypeVar("T")


class CliError(Exception):
    """A bad value, file or run: one line on stderr, exit status 1."""


class CliParser(argparse.ArgumentParser):
    """argparse with usage errors as one line `PROG: error: ...` and exit status 2 (the
    usage stays behind --help).
    """

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


def number_type(minimum: float, strict: bool = False, integer: bool = False):
    """An argparse `type`: a finite number (an integer with `integer`) >= minimum (> with
    `strict`).
    """
    kind = "an integer" if integer else "a number"

    def parse(text: str):
        try:
            value = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not {kind}: {text!r}") from None
        ok = math.isfinite(value) and (value > minimum if strict else value >= minimum)
        if not ok:
            raise argparse.ArgumentTypeError(
                f"must be {'>' if strict else '>='} {minimum:g}, got {text}"
            )
        return value

    return parse


# the metavar of a numeric option by its unit (add_number; else argparse's, the dest)
UNIT_METAVARS = {
    "s": "S",
    "h": "H",
    "Hz": "HZ",
    "%": "PCT",
    "B": "BYTES",
    "mm": "MM",
    "-": "N",
    "1": "FACTOR",
}


def add_number(
    parser, flags, unit: str, minimum: float, help: str, *, strict=False, integer=False, **kwargs
) -> None:
    """A numeric option (`flags`: one or a tuple) of `unit`: a finite number >= minimum (>
    with `strict`; an integer with `integer`); its help ends with the unit, the range, and
    the default or the value without an argument (`const`), as the settings tables say.
    """
    notes = [f"{'>' if strict else '>='} {minimum:g}"]
    if kwargs.get("default") is not None:
        notes.append(f"default {kwargs['default']:g}")
    if kwargs.get("const") is not None:
        notes.append(f"{kwargs['const']:g} without a value")
    if unit in UNIT_METAVARS:
        kwargs.setdefault("metavar", UNIT_METAVARS[unit])
    parser.add_argument(
        *((flags,) if isinstance(flags, str) else flags),
        type=number_type(minimum, strict=strict, integer=integer),
        help=f"{help} [{unit}] ({'; '.join(notes)})".replace("%", "%%"),
        **kwargs,
    )


def split_ros_args(argv: list[str] | None) -> tuple[list[str], list[str]]:
    """(the CLI's own arguments, `--ros-args ...` and what follows) of a command line."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        return argv[:i], argv[i:]
    return argv, []


class StopFlag:
    """Remembers the first SIGINT/SIGTERM instead of raising, for loops that end cleanly."""

    def __init__(self) -> None:
        self.signal: int | None = None

    def install(self) -> StopFlag:
        signal.signal(signal.SIGINT, self)
        signal.signal(signal.SIGTERM, self)
        return self

    def __call__(self, signum, frame) -> None:
        self.signal = signum

    def requested(self) -> bool:
        return self.signal is not None


def error_line(exc: BaseException) -> str:
    """One line for an expected error; an OSError says its reason and its file."""
    text = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
    if isinstance(exc, OSError) and exc.filename:
        text = f"{text}: '{exc.filename}'"
    return " ".join(str(text).split())


def print_error(prog: str, text: object, status: int = 1) -> int:
    """`PROG: error: TEXT` as one line on stderr; returns `status`."""
    print(f"{prog}: error: {' '.join(str(text).split())}", file=sys.stderr)
    return status


def input_extent(path: str | os.PathLike) -> Path:
    """What an input protects, resolved (links followed): a bag directory, also when given as
    its metadata.yaml or one of its storage files; any other file or directory itself.
    """
    p = Path(path).resolve()
    if p.is_file() and (p.name == "metadata.yaml" or (p.parent / "metadata.yaml").is_file()):
        return p.parent
    return p


def enclosing_bag(path: str | os.PathLike) -> Path | None:
    """The bag directory (one holding a metadata.yaml) that ``path`` is or lies in, if any."""
    p = Path(path).resolve()
    for d in (p, *p.parents):
        if (d / "metadata.yaml").is_file():
            return d
    return None


def _files(root: Path) -> list[Path]:
    if root.is_file():
        return [root]
    return [f for f in root.rglob("*") if f.is_file()] if root.is_dir() else []


def check_inputs_kept(
    targets: Mapping[str, str | os.PathLike | None],
    inputs: Iterable[str | os.PathLike | None],
    error: type[Exception] = CliError,
) -> None:
    """The one check every CLI runs: no output resolves to an input, into an input bag, or
    to a directory holding one (resolved paths, symbolic and hard links included).
    """
    extents = [(Path(i), input_extent(i)) for i in inputs if i]
    for key, target in targets.items():
        if not target:
            continue
        resolved = Path(target).resolve()
        for given, extent in extents:
            if resolved == extent or extent in resolved.parents or resolved in extent.parents:
                raise error(f"--{key} '{target}' would overwrite the input '{given}'")
            if resolved.is_file():
                mine = resolved.stat()
                for f in _files(extent):
                    st = f.stat()
                    if (st.st_dev, st.st_ino) == (mine.st_dev, mine.st_ino):
                        raise error(f"--{key} '{target}' is a link to the input '{f}'")


class StagedOutputs:
    """Output files (and directories, e.g. bags) staged as temporary names in their target
    directories: `reserve` creates them before the work, so an unwritable path fails early;
    `commit` renames all of them into place; `discard` removes every temporary and every
    directory it created.

    `directories`: key -> how to remove an existing target of that key at commit (the caller
    decides beforehand whether it may be replaced); `tmp(key)` is then a path to create.
    `inputs`: files and bags the outputs must leave alone (:func:`check_inputs_kept`; more
    can be given later with `protect`).
    """

    def __init__(
        self,
        targets: Mapping[str, str | os.PathLike | None],
        error: type[Exception] = CliError,
        directories: Mapping[str, Callable[[Path], object]] | None = None,
        inputs: Iterable[str | os.PathLike | None] = (),
    ) -> None:
        self.error = error
        self.targets = {k: Path(v) for k, v in targets.items() if v}
        self._remove = {k: f for k, f in (directories or {}).items() if k in self.targets}
        self._tmp: dict[str, Path] = {}
        self._created: list[Path] = []
        seen: dict[Path, str] = {}
        for key, path in self.targets.items():
            resolved = path.resolve()
            if resolved in seen:
                raise self.error(f"--{seen[resolved]} and --{key} name the same file '{path}'")
            seen[resolved] = key
            if key not in self._remove and path.is_dir():
                raise self.error(f"--{key} '{path}' is a directory")
        self.protect(*inputs)

    def protect(self, *inputs: str | os.PathLike | None) -> None:
        """Refuse (the error type) if an output would overwrite one of ``inputs``."""
        check_inputs_kept(self.targets, inputs, self.error)

    def _parent(self, path: Path) -> Path:
        parent = path.parent
        missing, p = [], parent
        while not p.exists() and p != p.parent:
            missing.append(p)
            p = p.parent
        if not p.is_dir():
            raise self.error(f"cannot create '{path}': '{p}' is not a directory")
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise self.error(f"cannot create directory '{parent}': {exc.strerror or exc}") from None
        finally:
            self._created.extend(d for d in reversed(missing) if d.is_dir())
        return parent

    def reserve(self) -> None:
        """Create the (empty) temporaries now, so an unwritable path fails before the work."""
        for key, path in self.targets.items():
            parent = self._parent(path)
            prefix = f".{path.name}."
            try:
                if key in self._remove:
                    self._tmp[key] = Path(tempfile.mkdtemp(prefix=prefix, dir=parent))
                    continue
                fd, name = tempfile.mkstemp(prefix=prefix, suffix=".tmp", dir=parent)
            except OSError as exc:
                raise self.error(f"cannot write --{key} '{path}': {exc.strerror or exc}") from None
            umask = os.umask(0)
            os.umask(umask)
            os.fchmod(fd, 0o666 & ~umask)  # as a plain open() would create it
            os.close(fd)
            self._tmp[key] = Path(name)

    def tmp(self, key: str) -> Path:
        """Where to write output `key` (inside its temporary directory for a directory)."""
        tmp = self._tmp[key]
        return tmp / self.targets[key].name if key in self._remove else tmp

    def write_with(self, key: str, writer: Callable[[Path], object]) -> None:
        """`writer(tmp(key))`; an OSError becomes a one-line error naming the output."""
        try:
            writer(self.tmp(key))
        except OSError as exc:
            raise self.error(
                f"cannot write --{key} '{self.targets[key]}': {exc.strerror or exc}"
            ) from None

    def write_text(self, key: str, text: str) -> None:
        self.write_with(key, lambda path: path.write_text(text, encoding="utf-8"))

    def commit(self) -> None:
        for key, path in self.targets.items():
            try:
                if key in self._remove:
                    if path.exists() or path.is_symlink():
                        self._remove[key](path)
                    os.rename(self.tmp(key), path)
                    self._tmp[key].rmdir()
                else:
                    os.replace(self._tmp[key], path)
            except OSError as exc:
                raise self.error(f"cannot write --{key} '{path}': {exc.strerror or exc}") from None
            del self._tmp[key]
        self._created = []

    def discard(self) -> None:
        for key, tmp in self._tmp.items():
            if key in self._remove:
                shutil.rmtree(tmp, ignore_errors=True)
            else:
                tmp.unlink(missing_ok=True)
        self._tmp = {}
        for d in reversed(self._created):
            with contextlib.suppress(OSError):
                d.rmdir()
        self._created = []


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def run_cli(
    prog: str,
    work: Callable[[], T],
    expected: tuple[type[BaseException], ...],
    on_failure: Callable[[], None] | None = None,
) -> tuple[int, T | None]:
    """Run a CLI's `work()` the way every seatvib CLI ends: (0, its result), or after one
    line on stderr (1, None) for an expected error or a bug, (130, None) for Ctrl-C or
    SIGTERM ("interrupted, nothing written"). `on_failure()` runs first on every failure
    (discard staged outputs, close a progress bar).
    """
    try:
        previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    except ValueError:  # not the main thread (in-process use)
        previous = None
    try:
        return 0, work()
    except BaseException as exc:
        if not isinstance(exc, (KeyboardInterrupt, Exception)):
            raise  # SystemExit and the like pass through
        if on_failure is not None:
            on_failure()
        if isinstance(exc, KeyboardInterrupt):
            print(f"{prog}: interrupted, nothing written", file=sys.stderr)
            return 130, None
        if isinstance(exc, expected):
            print(f"{prog}: error: {error_line(exc)}", file=sys.stderr)
        else:  # a bug: still one line, still nothing partial
            print(
                f"{prog}: error: unexpected {type(exc).__name__}: {error_line(exc)}",
                file=sys.stderr,
            )
        return 1, None
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def run_staged(
    prog: str,
    targets: Mapping[str, str | os.PathLike | None],
    work: Callable[[StagedOutputs], T],
    expected: tuple[type[BaseException], ...] = (CliError, ValueError, OSError),
    on_failure: Callable[[], None] | None = None,
    directories: Mapping[str, Callable[[Path], object]] | None = None,
    inputs: Iterable[str | os.PathLike | None] = (),
) -> tuple[int, T | None]:
    """`run_cli` of `work(outputs)`, outputs = StagedOutputs(targets, inputs=inputs): every
    staged output is discarded on any failure (after `on_failure()`).
    """
    staged: list[StagedOutputs] = []

    def run() -> T:
        staged.append(StagedOutputs(targets, CliError, directories, inputs))
        return work(staged[0])

    def failed():
        if on_failure is not None:
            on_failure()
        for outputs in staged:
            outputs.discard()

    return run_cli(prog, run, expected, failed)


def print_written(targets: Mapping[str, str | os.PathLike | None], prefix: str) -> None:
    """Print `prefix` and the paths of the staged outputs asked for, if any were."""
    written = [str(p) for p in targets.values() if p]
    if written:
        print(f"{prefix}{', '.join(written)}")


def add_flag_values(values: dict, args: argparse.Namespace, flags: Mapping[str, str]) -> dict:
    """`values` (from -p) with the settings given as flags (flag dest -> setting name) added;
    CliError when a flag and -p give one setting different values.
    """
    for dest, name in flags.items():
        value = getattr(args, dest)
        if value is None:
            continue
        if name in values and values[name] != value:
            raise CliError(f"{name} is given both as --{dest.replace('_', '-')} and as -p")
        values[name] = value
    return values
