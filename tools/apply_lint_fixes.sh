#!/usr/bin/env bash
# Re-apply the mechanical lint fixes of ruff.toml's rule set (idempotent; run after merges).
# All rules are checked (so RUF100 sees every noqa), only the listed ones fixed: the "unsafe"
# ones reviewed as behaviour-preserving here, then the safe ones, then the format.
#   bash tools/apply_lint_fixes.sh [PATH...]     (default: ros_ws tests bench tools)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
ruff="${RUFF:-$root/.venv/bin/ruff}"
paths=("$@")
[ ${#paths[@]} -gt 0 ] || paths=(ros_ws tests bench tools)
# unused unpacked names get a leading underscore; dict(a=1) -> {"a": 1}; contextlib.suppress;
# list(x for ...) -> [...]; set(x for ...) -> {...}; zip(x, x[1:]) -> itertools.pairwise(x)
"$ruff" check --quiet --exit-zero --fix --unsafe-fixes \
  --fixable RUF059,C408,SIM105,C416,C401,RUF007 "${paths[@]}"
# closing quotes on their own line, yoda conditions, sorted __all__/__slots__, dict.fromkeys,
# unused noqa comments, the imports the fixes above added
"$ruff" check --quiet --exit-zero --fix --fixable D209,SIM300,RUF022,RUF023,C420,RUF100,I001 "${paths[@]}"
"$ruff" format --quiet "${paths[@]}"
"$ruff" check --statistics "${paths[@]}" || true
