#!/usr/bin/env bash
# A second environment with the numeric stack of Ubuntu 24.04's apt (numpy 1.26.4,
# scipy 1.11.4, what a ROS 2 Jazzy install imports) over .venv's other packages, to run
# the unit tier on it (docs/ros_install.md):
#   bash tools/apt_numpy_env.sh && .venv-apt-numpy/bin/python -m pytest tests -m unit -q
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash tools/bootstrap.sh
venv="$root/.venv-apt-numpy"
main_site="$("$root/.venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
if [ ! -x "$venv/bin/python" ]; then
  "$root/.venv/bin/python" -m venv "$venv"
fi
site="$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps \
  numpy==1.26.4 scipy==1.11.4 2>&1 | { grep -v '^WARNING: Location' || true; }
# .venv's packages (and its editable seatvib installs) after this environment's own; the ROS
# wheels' libraries where their bootstrapper looks (this prefix's site-packages)
echo "import site; site.addsitedir('$main_site')" > "$site/zz_seatvib_main_venv.pth"
for libs in "$main_site"/ros_*.libs; do ln -sfn "$libs" "$site/$(basename "$libs")"; done
for lib in "$root"/.venv/lib/*.so*; do ln -sfn "$lib" "$venv/lib/$(basename "$lib")"; done
"$venv/bin/python" -c 'import numpy, scipy; print(f"apt_numpy_env: numpy {numpy.__version__}, scipy {scipy.__version__}")'
