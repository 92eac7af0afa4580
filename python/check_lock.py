"""Checks that python/Cargo.lock pins every crate it shares with the root Cargo.lock at a version
the root lock has, so that a build with CARGO_TARGET_DIR at the root target/ reuses what the
workspace build compiled. Run from anywhere: `python3 python/check_lock.py` (.ci/run does)."""

import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def versions(lock: Path) -> dict:
    found: dict = {}
    for name, version in re.findall(
        r'\[\[package\]\]\nname = "([^"]+)"\nversion = "([^"]+)"', lock.read_text()
    ):
        found.setdefault(name, set()).add(version)
    return found


root, ours = versions(HERE.parent / "Cargo.lock"), versions(HERE / "Cargo.lock")
off = {
    n: (sorted(ours[n]), sorted(root[n]))
    for n in ours.keys() & root.keys()
    if not ours[n] <= root[n]
}
for name, (py, rt) in sorted(off.items()):
    print(f"python/Cargo.lock pins {name} {', '.join(py)}; the root lock has {', '.join(rt)}")
if off:
    print(
        "copy the root Cargo.lock over python/Cargo.lock, then build the package:"
        " cargo adds the crates only it needs and drops the others"
    )
    sys.exit(1)
shared = len(ours.keys() & root.keys())
print(f"python/Cargo.lock: the {shared} crates shared with the root lock at its versions")
