#!/usr/bin/env bash
# Keep a benchmark suite's unfinished store in main's history without changing main's tree,
# so that a session that ends (or a new machine) can resume it:
#
#   .ci/keep_partial_store.sh STORE NAME "what it is, which worktree commit made it"
#
# copies STORE (a directory written by `tethernet-bench run --out STORE`, runner working files
# included) as partial/NAME/ into a side commit whose parent is HEAD, and merges that commit
# with `-s ours`: main's tree stays as it is; the store is one `git archive` away:
#
#   git archive <side commit> partial/NAME | tar -x -C /scratch
#
# A runner still writing into STORE is paused (SIGSTOP) while the copy is taken, so the copy
# is a consistent state: the runner's own files are written atomically and a run's journal
# is resumed from its last complete line. Run from the repository's root.
set -euo pipefail
[ $# -eq 3 ] || { echo "usage: $0 STORE NAME MESSAGE" >&2; exit 2; }
store=$(cd "$1" 2>/dev/null && pwd) || { echo "STORE: no directory $1" >&2; exit 2; }
name=$2
message=$3
case "$name" in
  ''|*/*|.*) echo "NAME: one plain directory name, got '$name'" >&2; exit 2 ;;
esac
[ -f "$store/config.json" ] || { echo "STORE: $store has no config.json (not a benchmark store)" >&2; exit 2; }
root=$(git rev-parse --show-toplevel)
stage=$(mktemp -d)
index=$(mktemp -u)
trap 'rm -rf "$stage" "$index"' EXIT
# the runner and its pool workers, if one holds the store's lock
pids=$(pgrep -f -- "--out $store" || true)
for p in $pids; do pids="$pids $(pgrep -P "$p" || true)"; done
[ -z "${pids// }" ] || kill -STOP $pids
mkdir -p "$stage/partial"
cp -r "$store" "$stage/partial/$name"
[ -z "${pids// }" ] || kill -CONT $pids
runs=$(find "$stage/partial/$name/runs" -name '*.json' 2>/dev/null | wc -l)
export GIT_INDEX_FILE=$index
git -C "$root" read-tree HEAD
git --git-dir="$root/.git" --work-tree="$stage" add -f "partial/$name"
tree=$(git -C "$root" write-tree)
side=$(git -C "$root" commit-tree "$tree" -p HEAD -m "$name, partial store ($runs runs finished): $message")
unset GIT_INDEX_FILE
git -C "$root" merge -q -s ours --no-edit -m "keep the partial store $name in history (main's tree unchanged): $side" "$side"
echo "$runs runs finished; side commit $side; restore: git archive $side partial/$name | tar -x -C DIR"
