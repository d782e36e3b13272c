"""Move the long part of essay module docstrings into docs/modules.md, leaving a summary.

    python tools/move_module_docs.py [--max-chars 800] [PATH...]   (default: ros_ws/src)

A module docstring over --max-chars keeps its first paragraph and a pointer; the other
paragraphs go to the module's section of docs/modules.md, except those that docs/*.md has
already (then the pointer names that file too). Idempotent: a module's section is replaced
when it is moved again. Re-run after merges; tools/long_docstrings.py lists what is left.
"""

from __future__ import annotations

import argparse
import ast
import difflib
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
TARGET = DOCS / "modules.md"
HEADER = """# Module notes

The longer explanations that were module docstrings, by module (moved by
`tools/move_module_docs.py`; the module keeps a summary and points here).
"""
SECTION = re.compile(r"^## `([\w.]+)`\n", re.M)


def _norm(text: str) -> str:
    return " ".join(text.replace("`", "").split()).lower()


def known_paragraphs() -> dict[str, str]:
    """Normalised paragraph -> the docs file holding it (docs/*.md but modules.md)."""
    out = {}
    for doc in sorted(DOCS.glob("*.md")):
        if doc != TARGET:
            for para in doc.read_text(encoding="utf-8").split("\n\n"):
                if len(para) > 80:
                    out.setdefault(_norm(para), f"docs/{doc.name}")
    return out


def already_in_docs(para: str, known: dict[str, str]) -> str | None:
    """The docs file that already says this paragraph, if one does."""
    n = _norm(para)
    for k, doc in known.items():
        if n in k:
            return doc
        match = difflib.SequenceMatcher(None, n, k, autojunk=False)
        if match.quick_ratio() > 0.85 and match.ratio() > 0.85:
            return doc
    return None


def as_markdown(para: str) -> str:
    """A paragraph as it reads in Markdown: one with an indented layout kept in a fence."""
    if any(line[:1].isspace() for line in para.splitlines()):
        return f"```text\n{para}\n```"
    return para


def module_name(path: Path) -> str:
    """ros_ws/src/PKG/PKG/a/b.py -> PKG.a.b."""
    rel = path.resolve().relative_to((ROOT / "ros_ws" / "src").resolve())
    return ".".join(rel.with_suffix("").parts[1:]).removesuffix(".__init__")


def split_module_docstring(source: str) -> tuple[int, int, str] | None:
    """(start, stop, body) of the module docstring literal in source, if it is plain."""
    tree = ast.parse(source)
    if not (tree.body and isinstance(tree.body[0], ast.Expr)):
        return None
    node = tree.body[0].value
    if not (isinstance(node, ast.Constant) and isinstance(node.value, str)):
        return None
    lines = source.splitlines(keepends=True)
    start = sum(len(x) for x in lines[: node.lineno - 1]) + node.col_offset
    stop = sum(len(x) for x in lines[: node.end_lineno - 1]) + node.end_col_offset
    literal = source[start:stop]
    if not literal.startswith('"""') or not literal.endswith('"""') or "\\" in literal:
        return None
    return start, stop, literal[3:-3]


def move(path: Path, max_chars: int, known: dict[str, str], sections: dict[str, str]) -> bool:
    """Shorten one module's docstring, recording the moved text in sections."""
    source = path.read_text(encoding="utf-8")
    found = split_module_docstring(source)
    if found is None or len(found[2]) <= max_chars:
        return False
    start, stop, body = found
    paras = [p for p in body.strip("\n").split("\n\n") if p.strip()]
    summary, rest = paras[0].strip(), paras[1:]
    moved, elsewhere = [], []
    for para in rest:
        doc = already_in_docs(para, known)
        if doc is None:
            moved.append(para.rstrip())
        elif doc not in elsewhere:
            elsewhere.append(doc)
    name = module_name(path)
    where = [f"docs/modules.md (`{name}`)"] if moved else []
    pointer = "More: " + ", ".join(where + elsewhere) + "."
    if moved:
        sections[name] = "\n\n".join(as_markdown(p) for p in moved) + "\n"
    new = f'"""{summary}\n\n{pointer}\n"""'
    path.write_text(source[:start] + new + source[stop:], encoding="utf-8")
    return True


def read_sections() -> dict[str, str]:
    """The module sections docs/modules.md holds now."""
    if not TARGET.exists():
        return {}
    text = TARGET.read_text(encoding="utf-8")
    marks = list(SECTION.finditer(text))
    ends = [m.start() for m in marks[1:]] + [len(text)]
    return {m.group(1): text[m.end() : end].strip("\n") + "\n" for m, end in zip(marks, ends)}


def main(argv: list[str] | None = None) -> int:
    """Move the long module docstrings under the paths; print each module moved."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="*", type=Path)
    parser.add_argument("--max-chars", type=int, default=800)
    args = parser.parse_args(argv)
    paths = args.paths or [ROOT / "ros_ws" / "src"]
    files = sorted(f for p in paths for f in ([p] if p.is_file() else p.rglob("*.py")))
    files = [f for f in files if "test" not in f.parts and f.name != "setup.py"]
    files = [f for f in files if "launch" not in f.parts]
    known, sections = known_paragraphs(), read_sections()
    moved = [f for f in files if move(f, args.max_chars, known, sections)]
    for f in moved:
        print(f"moved: {module_name(f)}")
    if sections:
        body = "\n".join(f"## `{name}`\n\n{sections[name]}" for name in sorted(sections))
        TARGET.write_text(HEADER + "\n" + body, encoding="utf-8")
    print(f"move_module_docs: {len(moved)} docstrings shortened", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
