#!/usr/bin/env bash
# Install the declared minimum versions of the core dependencies (the ">=" floors of
# pyproject.toml) into a fresh environment and run the fast tests there (issue 11).
#   .ci/min_versions.sh [VENV_DIR [PYTEST ARGS...]]   (default /tmp/tethernet-min, the fast tests)
# The floors are read from pyproject.toml, so a raised floor is checked without editing this.
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${1:-/tmp/tethernet-min}"
shift || true
python3 -m venv "$venv"
. "$venv/bin/activate"
python -m pip install --quiet --upgrade pip
floors=$(python - <<'PY'
import re, tomllib
deps = tomllib.load(open("pyproject.toml", "rb"))["project"]["dependencies"]
pins = []
for dep in deps:
    m = re.fullmatch(r"([A-Za-z0-9_.\-\[\]]+)\s*>=\s*([0-9][^,;\s]*)", dep.split(";")[0].strip())
    if not m:
        raise SystemExit(f"pyproject.toml: cannot read a floor from {dep!r}")
    pins.append(f"{m.group(1)}=={m.group(2)}")
print(" ".join(pins))
PY
)
echo "floors: $floors"
# the floors themselves, then the package without letting pip move them
python -m pip install --quiet $floors pytest pytest-xdist hypothesis
python -m pip install --quiet --no-deps -e .
python -m pip check
python -m pip freeze | grep -i -E "^($(echo "$floors" | sed -E 's/==[^ ]*//g; s/ /|/g'))=="
python -m pytest -n 2 -q -p no:cacheprovider "$@"
