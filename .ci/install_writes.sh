#!/usr/bin/env bash
# Check that the studies write only under --out, never inside the installed package (issue 11).
#   .ci/install_writes.sh [VENV] [OUT]        (defaults /tmp/tethernet-installed, /tmp/x)
# A non-editable install (pip install .) into a fresh venv that borrows the heavy dependencies
# from the system (--system-site-packages); each study then runs in quick mode from a copy of
# studies/ alone, so that tethernet_gym, optimizers and benchmarks come from site-packages.
# Afterwards every file changed under the venv or the copy is listed: there must be none
# besides Python's and numba's caches (__pycache__), which the script lists apart.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
venv="${1:-/tmp/tethernet-installed}"
out="${2:-/tmp/x}"
work="$(mktemp -d)"
rm -rf "$venv" "$out"
python3 -m venv --system-site-packages "$venv"
"$venv/bin/pip" install --quiet --no-deps "$repo" 2>&1 | grep -v "^WARNING: Location" || true
cp -r "$repo/studies" "$work/studies"
cd "$work"
py="$venv/bin/python"
"$py" -c "import tethernet_gym; print('tethernet_gym from', tethernet_gym.__file__)"
stamp="$work/.stamp"
touch "$stamp"
sleep 1
run() { echo "+ python -m studies.$*"; "$py" -m "studies.$@" > "$out.$1.log" 2>&1 || {
    echo "FAILED: see $out.$1.log"; tail -5 "$out.$1.log"; exit 1; }; }
run parameter_table --out "$out/parameter_table"
run chen2019_targets --members 2 --out "$out/chen2019_targets"
run calibrate_chen2019 --budget 3 --members 1 --t-max 3 --out "$out/calibrate_chen2019"
run vector_env_speed --num-envs 2 --repeats 1 --out "$out/vector_env_speed"
run run_committed --quick --workers 2 --out "$out/run_committed"
run paper_study --quick --workers 2 --out "$out/paper_study"
echo "files written under $out:"
find "$out" -type f | sed "s#^$out/##" | cut -d/ -f1 | sort | uniq -c
echo "files changed outside $out (venv and the studies' copy), caches apart:"
changed=$(find "$venv" "$work" -type f -newer "$stamp" ! -path '*/__pycache__/*' | grep -v "^$out" || true)
caches=$(find "$venv" "$work" -type f -newer "$stamp" -path '*/__pycache__/*' | wc -l)
echo "${changed:-none}"
echo "cache files (__pycache__: Python bytecode and numba's compiled kernels): $caches"
find "$venv" -type f -newer "$stamp" -path '*/__pycache__/*' \( -name '*.nbi' -o -name '*.nbc' \) \
    | sed "s#^$venv/##" | cut -d/ -f1-5 | sort | uniq -c
test -z "$changed"
