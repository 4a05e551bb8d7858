#!/usr/bin/env python3
"""How far the golden results moved between two commits: every number of the JSON files
under tests/golden/ (the scenarios' metrics, the batch, the rig, the paper's report) at OLD
against NEW, the largest relative difference per key, counts (steps, right-hand sides,
factorisations, rejections) apart from values. A re-bless of the goldens quotes these
numbers (tests/golden.rs: "explained: which values, by how much").

    tools/golden_diff.py OLD [NEW]      # NEW defaults to the working tree
    tools/golden_diff.py HEAD~1 HEAD

Relative difference: |a - b| / max(|a|, |b|) (0 when both are 0). Run from the repository.
"""

import json
import subprocess
import sys
from pathlib import Path

COUNTS = ("steps", "rhs_evals", "jac_evals", "lu_factorizations", "rejected", "kink", "attempt")


def read(rev, path):
    if rev is None:
        return Path(path).read_text()
    out = subprocess.run(["git", "show", f"{rev}:{path}"], capture_output=True, text=True)
    if out.returncode != 0:
        return None
    return out.stdout


def documents(text):
    try:
        return [json.loads(text)]
    except json.JSONDecodeError:
        return [json.loads(line) for line in text.splitlines() if line.strip()]


def flat(o, pre=""):
    if isinstance(o, dict):
        for k, v in o.items():
            yield from flat(v, f"{pre}.{k}" if pre else k)
    elif isinstance(o, list):
        for i, v in enumerate(o):
            yield from flat(v, f"{pre}[{i}]")
    else:
        yield pre, o


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit("usage: tools/golden_diff.py OLD [NEW]")
    old_rev, new_rev = sys.argv[1], (sys.argv[2] if len(sys.argv) == 3 else None)
    listed = subprocess.run(
        ["git", "ls-files", "tests/golden"], capture_output=True, text=True, check=True
    ).stdout.split()
    worst = {}
    changed_files = 0
    for path in sorted(p for p in listed if p.endswith(".json")):
        old, new = read(old_rev, path), read(new_rev, path)
        if old is None or new is None:
            print(f"{path}: only at {'NEW' if old is None else 'OLD'}")
            continue
        if old != new:
            changed_files += 1
        for a, b in zip(documents(old), documents(new)):
            fa, fb = dict(flat(a)), dict(flat(b))
            for k, x in fa.items():
                y = fb.get(k)
                if isinstance(x, bool) or not isinstance(x, (int, float)):
                    continue
                if not isinstance(y, (int, float)) or isinstance(y, bool):
                    continue
                scale = max(abs(x), abs(y))
                d = 0.0 if scale == 0 else abs(x - y) / scale
                leaf = k.split(".")[-1].split("[")[0]
                kind = "count" if any(c in leaf for c in COUNTS) else "value"
                if d > worst.get((kind, leaf), (-1.0,))[0]:
                    worst[(kind, leaf)] = (d, Path(path).name, k, x, y)
    print(f"{changed_files} golden JSON files differ ({old_rev} -> {new_rev or 'working tree'})")
    print("kind  key                              largest rel. diff  file: where, old -> new")
    for (kind, leaf), (d, name, k, x, y) in sorted(worst.items(), key=lambda kv: -kv[1][0]):
        if d == 0:
            continue
        print(f"{kind:5} {leaf:32} {d:9.2e}          {name}: {k}, {x} -> {y}")


if __name__ == "__main__":
    main()
