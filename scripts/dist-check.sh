#!/usr/bin/env bash
# Build the sdist and the wheel, then install the wheel (core dependencies only) in a new
# virtual environment outside the source tree and run the package's main job there.
set -euo pipefail
cd "$(dirname "$0")/.."
rm -rf dist
.venv/bin/python -m build --sdist --wheel --outdir dist . >/dev/null
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 -m venv "$work/venv"
"$work/venv/bin/python" -m pip install --quiet dist/*.whl
tar -tzf dist/*.tar.gz > "$work/sdist-files"
grep -q "src/pinadapt/robots/two_link.urdf" "$work/sdist-files"
cd "$work"
# The main job with the core install (no extras): tables, files and figures, exit 0.
"$work/venv/bin/pinadapt" reproduce --out "$work/results" >/dev/null
test -s "$work/results/metrics.json"
test -s "$work/results/errors.png"
"$work/venv/bin/python" -c "import pinadapt, sys; assert 'matplotlib' not in sys.modules; print('dist-check: wheel', pinadapt.__version__, 'installs and reproduces in a clean venv')"
