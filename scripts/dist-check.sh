#!/usr/bin/env bash
# Build the sdist and the wheel, then install the wheel (core dependencies only) in a new
# virtual environment outside the source tree and run the package's main job there. Then
# the compiled control period's wheel (ext/, built against this venv's pin, requiring
# exactly that pin) is installed beside it: a run must then use the compiled period.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
rm -rf dist
.venv/bin/python -m build --sdist --wheel --outdir dist . >/dev/null
.venv/bin/python -m pip wheel --quiet --no-build-isolation --no-deps --wheel-dir dist ./ext
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 -m venv "$work/venv"
"$work/venv/bin/python" -m pip install --quiet dist/pinadapt-[0-9]*.whl
tar -tzf dist/*.tar.gz > "$work/sdist-files"
grep -q "src/pinadapt/robots/two_link.urdf" "$work/sdist-files"
cd "$work"
# The main job with the core install (no extras): tables, files and figures, exit 0.
"$work/venv/bin/pinadapt" reproduce --out "$work/results" >/dev/null
test -s "$work/results/metrics.json"
test -s "$work/results/errors.png"
"$work/venv/bin/python" -c "import pinadapt, sys; assert 'matplotlib' not in sys.modules; print('dist-check: wheel', pinadapt.__version__, 'installs and reproduces in a clean venv')"

# The compiled period from its wheel: it loads (same pin), the controller and the plant of a
# robot with mimic joints run compiled, and a run that requires it (PINADAPT_COMPILED=1)
# completes; no path of the build machine is needed at run time.
if unzip -p "$root"/dist/pinadapt_compiled-*.whl '*.so' | grep -a -q "$root/.*cmeel\.prefix/lib"; then
	echo "dist-check: the compiled period's library loads pin's from the build tree $root" >&2
	exit 1
fi
"$work/venv/bin/python" -m pip install --quiet "$root"/dist/pinadapt_compiled-*.whl
"$work/venv/bin/python" - <<'PY'
import pinadapt
from pinadapt import compiled

assert compiled.unavailable_reason() is None, compiled.unavailable_reason()
robot = pinadapt.load_robot("panda")
assert pinadapt.AdaptiveController(robot, K=10, Lambda=5).compiled
assert pinadapt.Plant(robot).compiled
PY
PINADAPT_COMPILED=1 "$work/venv/bin/pinadapt" run --robot ur5 --duration 1 --out "$work/ur5" >/dev/null
test -s "$work/ur5/metrics.json"
echo "dist-check: the compiled period's wheel installs beside it and runs (pin $("$work/venv/bin/python" -c 'import pinocchio; print(pinocchio.__version__)'))"
