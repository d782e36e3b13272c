"""List module docstrings that are essays, quote timings, or point at NOTES.md by another path.

    python tools/long_docstrings.py [--max-chars 800] [--check] [PATH...]

Prints `file: N chars` for each module docstring over --max-chars, `file:line: timing` for a
measured time in any docstring (a duration next to "took", "faster", ...; "N x real time"),
and `file:line: NOTES.md` for a reference to the paper's notes written other than as
../shared/paper/NOTES.md (--fix-notes rewrites the bare ones). With --check, exits 1 when
it printed anything. Default paths: ros_ws/src tests bench tools.
"""

from __future__ import annotations

import argparse
import ast
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_PATHS = ("ros_ws/src", "tests", "bench", "tools")
DURATION = re.compile(r"\b\d+(?:\.\d+)?\s*(?:ms|us|s)\b")
MEASURED = re.compile(r"\b(?:takes|took|measured|per call|faster|slower)\b", re.IGNORECASE)
RATIO = re.compile(r"\b\d+(?:\.\d+)?\s*x\s+(?:real[- ]time|faster|slower)", re.IGNORECASE)
NOTES_REF = re.compile(r"[\w./~-]*NOTES\.md")
GOOD_NOTES = "../shared/paper/NOTES.md"


def docstrings(tree: ast.Module):
    """(node, docstring constant) of the module, its classes and functions."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if (
                body
                and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)
            ):
                yield node, body[0].value


def findings(path: Path, max_chars: int) -> list[str]:
    """The lines this tool prints for one source file."""
    try:
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    except SyntaxError as exc:
        return [f"{path}: not parsed ({exc.msg})"]
    out = []
    for node, const in docstrings(tree):
        text = const.value
        if isinstance(node, ast.Module) and len(text) > max_chars:
            out.append(f"{path}: module docstring {len(text)} chars")
        for k, line in enumerate(text.splitlines()):
            if RATIO.search(line) or (DURATION.search(line) and MEASURED.search(line)):
                out.append(f"{path}:{const.lineno + k}: timing: {line.strip()}")
    for k, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        for ref in NOTES_REF.findall(line):
            if ref != GOOD_NOTES:
                out.append(f"{path}:{k}: NOTES.md as {ref} (not {GOOD_NOTES})")
    return out


def fix_notes_refs(path: Path) -> bool:
    """Write a bare ``NOTES.md`` as ``../shared/paper/NOTES.md``; True if the file changed."""
    text = path.read_text(encoding="utf-8")
    new = re.sub(r"(?<![\w./~-])NOTES\.md", GOOD_NOTES, text)
    if new != text:
        path.write_text(new, encoding="utf-8")
    return new != text


def main(argv: list[str] | None = None) -> int:
    """Print the findings under the paths; with --check, exit 1 if there are any."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="*", type=Path)
    parser.add_argument("--max-chars", type=int, default=800)
    parser.add_argument("--check", action="store_true", help="exit 1 when anything is listed")
    parser.add_argument("--fix-notes", action="store_true", help="write bare NOTES.md in full")
    args = parser.parse_args(argv)
    paths = args.paths or [ROOT / p for p in DEFAULT_PATHS]
    files = sorted(f for p in paths for f in ([p] if p.is_file() else p.rglob("*.py")))
    files = [f for f in files if f.resolve() != Path(__file__).resolve()]
    if args.fix_notes:
        for f in files:
            fix_notes_refs(f)
    found = [line for f in files for line in findings(f, args.max_chars)]
    for line in found:
        print(line)
    print(f"long_docstrings: {len(found)} findings in {len(files)} files", file=sys.stderr)
    return 1 if args.check and found else 0


if __name__ == "__main__":
    sys.exit(main())
