#!/usr/bin/env bash
# Check that the studies write only under --out, never inside the installed package (issue 11).
#   .ci/install_writes.sh [VENV] [OUT]        (defaults /tmp/tethernet-installed, /tmp/x)
# A non-editable install (pip install .) into a fresh venv that borrows the heavy dependencies
# from the system (--system-site-packages); each study then runs in quick mode from a copy of
# studies/ alone, so that tethernet_gym, optimizers and benchmarks come from site-packages.
# Afterwards every file changed under the venv or the copy is listed: there must be none
# besides Python's and numba's caches (__pycache__), which the script lists apart. Every study
# script in studies/ is run (a test in tests/test_architecture.py keeps this list complete);
# the helpers they import (ensembles, paper_values, ...) are not scripts. A study whose exit
# status 1 is a verdict (a target not met at these tiny sizes) is run with `verdict`.
# The paper study is skipped when SKIP_PAPER_STUDY=1 (its quick form takes 10-40 min).
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
venv="${1:-/tmp/tethernet-installed}"
out="${2:-/tmp/x}"
work="$(mktemp -d)"
rm -rf "$venv" "$out" "$out.logs"
python3 -m venv --system-site-packages "$venv"
"$venv/bin/pip" install --quiet --no-deps "$repo" 2>&1 | grep -v "^WARNING: Location" || true
cp -r "$repo/studies" "$work/studies"
cd "$work"
py="$venv/bin/python"
"$py" -c "import tethernet_gym; print('tethernet_gym from', tethernet_gym.__file__)"
stamp="$work/.stamp"
touch "$stamp"
sleep 1
log="$out.logs"
mkdir -p "$log"
# run NAME ARGS...: exit status 0 required; verdict NAME ARGS...: 0 or 1 (the study's verdict)
run() { echo "+ python -m studies.$*"; "$py" -m "studies.$@" > "$log/$1.log" 2>&1 || {
    echo "FAILED: see $log/$1.log"; tail -5 "$log/$1.log"; exit 1; }; }
verdict() { echo "+ python -m studies.$*"; local rc=0; "$py" -m "studies.$@" > "$log/$1.log" 2>&1 \
    || rc=$?; if [ "$rc" -gt 1 ]; then echo "FAILED ($rc): see $log/$1.log"; tail -5 "$log/$1.log"
    exit 1; fi; [ "$rc" -eq 0 ] || echo "  (exit 1: its verdict, a target not met at this size)"; }
run parameter_table --out "$out/parameter_table"
run chen2019_targets --members 2 --out "$out/chen2019_targets"
run calibrate_chen2019 --budget 3 --members 1 --t-max 3 --out "$out/calibrate_chen2019"
run calibrate_chen2019_v2 --budget 2 --popsize 2 --members 1 --t-max 3 --out "$out/calibrate_chen2019_v2"
run chen2019_v2_physics --members 1 --out "$out/chen2019_v2_physics"
run chen2019_v2_targets --members 1 --opt-budget 2 --opt-members 1 --ledger-seeds 1 --out "$out/chen2019_v2_targets"
run chen2019_v2_tradeoff --units 4.54 --end-ratios 0.413 --members 2 --optimality-members 0 --out "$out/chen2019_v2_tradeoff"
run vector_env_speed --num-envs 2 --repeats 1 --out "$out/vector_env_speed"
run sim_speed --repeats 1 --batch 2 --out "$out/sim_speed/sim_speed.md"
run step_profile --repeats 1 --calls 10 --out "$out/step_profile/step_profile.md"
run batch_layout --repeats 1 --runs 1 2 --out "$out/batch_layout/batch_layout.md"
verdict mts_check --members 2 --ladder 4e-5 --out "$out/mts_check"
run mts_sweep --members 2 --substeps 3 --ring-substeps --fine-dt 1e-5 --out "$out/mts_sweep"
run refinement_report --members 1 --out "$out/refinement_report"
verdict jade_check --runs 1 --out "$out/jade_check"
verdict optimizer_overhead --iterations --optimizers random --repeats 1 --out "$out/optimizer_overhead"
run published_comparison --quick --optimizers random,rbfbs --seeds 1 --workers 1 --out "$out/published_comparison"
run optimizer_ablation --study rbfbs-form --seeds 1 --problems sphere-3d --variants "paper form, unit c" --out "$out/optimizer_ablation"
run discrepancy_eval --quick --no-single-call --workers 1 --out "$out/discrepancy_eval"
run run_committed --quick --workers 2 --out "$out/run_committed"
# a store of today's problem (a committed one may predate a preset change, which the replay refuses)
run run_committed --quick --suite robust-q4 --workers 2 --out "$out/run_committed_robust"
run recommendation_check --store "$out/run_committed_robust" --optimizers random --validation-k 1 --out "$out/recommendation_check"
run optimizer_scorecard --stores "$out/run_committed_robust" --optimizer random --out "$out/optimizer_scorecard"
run ask_replay --store "$out/run_committed_robust" --optimizers random --seeds 1 --out "$out/ask_replay"
[ "${SKIP_PAPER_STUDY:-0}" = 1 ] || run paper_study --quick --workers 2 --out "$out/paper_study"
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
