"""The core runs on the numeric stack of a ROS 2 Jazzy apt install (Ubuntu 24.04: numpy 1.26,
scipy 1.11): no NumPy-2-only or SciPy >= 1.12-only name is used. The unit tier on that stack:
tools/apt_numpy_env.sh (docs/ros_install.md).
"""

import ast
from pathlib import Path

import pytest

pytestmark = pytest.mark.unit

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "ros_ws/src"
# names new in NumPy 2.0 (the array-API aliases and additions); none exists in numpy 1.26
NUMPY2_ONLY = {
    "trapezoid", "concat", "permute_dims", "unique_values", "unique_counts",
    "unique_inverse", "unique_all", "bitwise_left_shift", "bitwise_right_shift",
    "bitwise_invert", "astype", "matrix_transpose", "vecdot", "vecmat", "matvec",
    "cumulative_sum", "cumulative_prod", "isdtype", "pow", "acos", "asin", "atan",
    "acosh", "asinh", "atanh", "atan2",
}  # fmt: skip
NUMPY2_LINALG_ONLY = {"matrix_norm", "vector_norm", "vecdot", "matrix_transpose", "svdvals"}
SCIPY_NEWER_ONLY = {"ShortTimeFFT", "cumulative_simpson"}
# scipy.stats.qmc engines take `rng=` from SciPy 1.15 on only (`seed=` before)
QMC_ENGINES = {"LatinHypercube", "Sobol", "Halton", "PoissonDisk", "MultinomialQMC"}


def _dotted(node) -> str:
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        parts.append(node.id)
    return ".".join(reversed(parts))


def offending_names(tree: ast.AST) -> list[str]:
    """`np.X` / `numpy.X` / `np.linalg.X` / scipy names that numpy 1.26 or scipy 1.11 lack,
    as attribute uses or `from ... import` names.
    """
    aliases = {"numpy": "numpy"}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name == "numpy":
                    aliases[a.asname or a.name] = "numpy"
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            dotted = _dotted(node).split(".")
            if aliases.get(dotted[0]) == "numpy":
                if len(dotted) == 2 and dotted[1] in NUMPY2_ONLY:
                    bad.append(".".join(dotted))
                if len(dotted) == 3 and dotted[1] == "linalg" and dotted[2] in NUMPY2_LINALG_ONLY:
                    bad.append(".".join(dotted))
            if dotted[-1] in SCIPY_NEWER_ONLY:
                bad.append(".".join(dotted))
        elif (
            isinstance(node, ast.Call)
            and _dotted(node.func).split(".")[-1] in QMC_ENGINES
            and any(k.arg == "rng" for k in node.keywords)
        ):
            bad.append(f"{_dotted(node.func)}(rng=...)")
        elif isinstance(node, ast.ImportFrom) and node.module:
            names = {a.name for a in node.names}
            if node.module == "numpy":
                bad += sorted(names & NUMPY2_ONLY)
            if node.module.startswith("scipy"):
                bad += sorted(names & SCIPY_NEWER_ONLY)
    return bad


def test_the_check_finds_numpy2_only_names():
    code = "import numpy as np\nfrom scipy.signal import ShortTimeFFT\nnp.trapezoid(y)\n"
    assert sorted(offending_names(ast.parse(code))) == ["ShortTimeFFT", "np.trapezoid"]
    assert offending_names(ast.parse("import numpy\nnumpy.linalg.vector_norm(x)\n"))
    assert offending_names(ast.parse("qmc.LatinHypercube(d=2, rng=g)\n"))


@pytest.mark.parametrize("path", sorted(SRC.rglob("*.py")), ids=lambda p: str(p.relative_to(SRC)))
def test_no_numpy2_or_new_scipy_only_names(path):
    assert offending_names(ast.parse(path.read_text(), str(path))) == []
