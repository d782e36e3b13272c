#!/usr/bin/env bash
# Regenerate the sample bags in bags/ (committed; see bags/README.md) with the suite itself:
#   simulate (offline seat model -> rosbag2 MCAP bag, the simulator node's topics and types)
#   -> seat_common.bag.copy_bag (re-written as zstd-compressed MCAP with chunk CRCs, same topics,
#      definitions, offered QoS, record times and custom data)
#   -> analyze_bag --json (the numbers bags/README.md quotes, kept as NAME.analysis.json)
# Deterministic: the same command gives the same bags (seeded excitations, zstd).
#   bash tools/make_sample_bags.sh [OUT_DIR]        (default bags/)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/bags}"
bin="$root/.venv/bin"
rate=200
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$out"

sample() {
  local name="$1"
  shift
  "$bin/simulate" "$@" --rate "$rate" --output "$tmp/$name" --json "$out/$name.simulate.json" \
    --quiet
  "$bin/python" -c 'import sys
from seat_common.bag import copy_bag
copy_bag(sys.argv[1], sys.argv[2], compression="zstd", overwrite=True)' \
    "$tmp/$name" "$out/$name"
  (cd "$out" && "$bin/analyze_bag" "$name" --json "$name.analysis.json" --quiet)
  echo "make_sample_bags: $out/$name ($(du -sh "$out/$name" | cut -f1))"
}

# the rig protocol of the paper (Section 4.2): 0.5-20 Hz sine sweep at 2 m/s^2 r.m.s., 120 s
sample rig_sweep --excitation rms_sweep --duration 120
# the paper's ADAMS drive function sweep(time, 5.0, 0.0, 0.1, 20.0, 20.0, 0.01): 5 mm
# displacement chirp 0.1 -> 20 Hz over 20 s (Section 4.1, Eq. 13), one pass
sample paper_sweep --excitation sweep --amplitude-mm 5 --f-start 0.1 --f-end 20 \
  --sweep-duration 20 --duration 20
# a sine dwell at 2 Hz, 5 mm floor displacement amplitude, 60 s
sample sine_dwell_2hz --excitation sine --frequency 2 --amplitude-mm 5 --duration 60
# ISO 7096 input spectral class EM6, seed 1, 120 s
sample em6_random --excitation em --em-class EM6 --seed 1 --duration 120

# the numbers table of bags/README.md (between its markers), from the JSON just written
"$bin/python" - "$out" <<'PY'
import json, re, sys
from pathlib import Path
from seat_common.bag import bag_message_counts
out = Path(sys.argv[1])
rows = ["| bag | samples | size | resonance [Hz] | peak TR | damping ratio | SEAT | "
        "a_w floor / seat [m/s^2] | method | simulate TR r.m.s. |",
        "|---|---|---|---|---|---|---|---|---|---|"]
def f(v, fmt=".3f"):
    return "n/a" if v is None else format(v, fmt)
for name in ("rig_sweep", "paper_sweep", "sine_dwell_2hz", "em6_random"):
    a = json.loads((out / f"{name}.analysis.json").read_text())
    s = json.loads((out / f"{name}.simulate.json").read_text())
    size = sum(p.stat().st_size for p in (out / name).iterdir()) / 1e6
    total = sum(bag_message_counts(out / name).values())
    rows.append(f"| `{name}` | {a['samples']} ({a['duration_s']:g} s at {a['sample_rate_hz']:g} Hz"
                f"), {total} messages | {size:.1f} MB | {f(a['resonance_frequency_hz'])} | "
                f"{f(a['peak_transmissibility'])} | {f(a['damping_ratio'])} | "
                f"{f(a['seat_value'])} | {f(a['floor']['aw'])} / {f(a['seat']['aw'])} | "
                f"{a['method']} ({a['segments']} segment(s)) | "
                f"{f(s['transmissibility_rms'], '.4f')} |")
readme = out / "README.md"
if readme.is_file():
    text = readme.read_text()
    table = "\n".join(rows)
    new = re.sub(r"(<!-- numbers:begin -->\n).*?(\n<!-- numbers:end -->)",
                 lambda m: m.group(1) + table + m.group(2), text, flags=re.S)
    readme.write_text(new)
    print("make_sample_bags: numbers table of", readme, "updated")
else:
    print("\n".join(rows))
PY
