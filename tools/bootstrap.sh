#!/usr/bin/env bash
# Create .venv at the repo root on a bare machine and install seatvib into it.
# Idempotent: re-runs pip only when requirements or package metadata changed.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
py="${PYTHON:-python3.11}"
command -v "$py" >/dev/null 2>&1 || py=python3
venv="$root/.venv"
stamp="$venv/.seatvib-installed"
inputs=(requirements.txt constraints.txt ros_ws/src/*/setup.py ros_ws/src/*/setup.cfg ros_ws/src/*/package.xml)
hash_now="$(cat "${inputs[@]}" | sha256sum | cut -d' ' -f1)"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$hash_now" ] && [ -x "$venv/bin/python" ]; then
  exit 0
fi
echo "bootstrap: creating $venv" >&2
[ -x "$venv/bin/python" ] || "$py" -m venv "$venv"
# pip warns about every local index folder that lacks a package; those lines are noise.
pipq() { "$venv/bin/python" -m pip "$@" 2>&1 | { grep -v '^WARNING: Location' || true; }; return "${PIPESTATUS[0]}"; }
pipq install --quiet --disable-pip-version-check -r requirements.txt
for pkg in seat_common seat_sim seat_analysis seat_optimizer seat_bringup; do
  pipq install --quiet --disable-pip-version-check --no-deps \
    --no-build-isolation -e "ros_ws/src/$pkg"
done
# iproute2 (`ip netns`) for the across-machines test: installed only where missing and root
command -v ip >/dev/null 2>&1 || { [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1 \
  && apt-get update -qq && apt-get install -y -qq iproute2 >/dev/null; } || true
echo "$hash_now" > "$stamp"
echo "bootstrap: done" >&2
