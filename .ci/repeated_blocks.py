"""List blocks of six or more lines that occur more than once in the project's code (issue 11).

    python .ci/repeated_blocks.py [--min-lines 6] [PATH ...]    (default: the four packages)

Lines are compared stripped, with blank lines, comments and docstring-only lines left out, so
that reformatting does not hide a copy. Each repeated block is printed once with every place it
occurs; the exit status is 0 (the scan informs, a reader judges: table data and argparse
declarations may repeat, logic should not).
"""

from __future__ import annotations

import argparse
import hashlib
from collections import defaultdict
from pathlib import Path

PACKAGES = ("tethernet_gym", "optimizers", "benchmarks", "studies")


def significant_lines(path: Path) -> list[tuple[int, str]]:
    out = []
    for number, line in enumerate(path.read_text().splitlines(), 1):
        text = line.strip()
        if not text or text.startswith("#") or text in ('"""', "'''"):
            continue
        out.append((number, text))
    return out


def repeated_blocks(paths: list[Path], n: int) -> list[list[tuple[Path, int, int]]]:
    windows: dict[str, list[tuple[Path, int, int]]] = defaultdict(list)
    for path in paths:
        lines = significant_lines(path)
        for i in range(len(lines) - n + 1):
            chunk = "\n".join(text for _, text in lines[i : i + n])
            key = hashlib.sha1(chunk.encode()).hexdigest()
            windows[key].append((path, lines[i][0], lines[i + n - 1][0]))
    blocks = []
    seen: set[tuple[Path, int]] = set()
    for places in windows.values():
        if len(places) < 2 or (places[0][0], places[0][1]) in seen:
            continue
        # consecutive windows of one copy are one block: report its first window only
        for path, start, end in places:
            for k in range(start, end + 1):
                seen.add((path, k))
        blocks.append(places)
    return blocks


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("paths", nargs="*", type=Path)
    ap.add_argument("--min-lines", type=int, default=6)
    args = ap.parse_args()
    roots = args.paths or [Path(p) for p in PACKAGES]
    files = sorted(f for r in roots for f in ([r] if r.is_file() else r.rglob("*.py")))
    blocks = repeated_blocks(files, args.min_lines)
    for places in blocks:
        print(" = ".join(f"{p}:{a}-{b}" for p, a, b in places))
    print(f"{len(blocks)} repeated blocks of >= {args.min_lines} lines in {len(files)} files")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
