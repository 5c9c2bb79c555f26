"""Hash every output file of every shipped recipe (summary.json without its wall times).

    python scripts/output_hashes.py OUT.json            # run all recipes, write the hashes
    python scripts/output_hashes.py OUT.json --compare BASE.json
    python scripts/output_hashes.py OUT.json --compare BASE.json --recipes paper_s_plus,si_ridge

A behaviour-preserving change must leave every hash unchanged.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _strip_times(x):
    if isinstance(x, dict):
        return {k: _strip_times(v) for k, v in x.items() if k not in ("seconds",)}
    if isinstance(x, list):
        return [_strip_times(v) for v in x]
    return x


def hashes(out: Path) -> dict[str, str]:
    result = {}
    for f in sorted(p for p in out.rglob("*") if p.is_file()):
        data = f.read_bytes()
        if f.name == "summary.json":
            data = json.dumps(_strip_times(json.loads(data)), sort_keys=True).encode()
        result[str(f.relative_to(out))] = hashlib.sha256(data).hexdigest()
    return result


def main(argv: list[str]) -> int:
    target = Path(argv[0])
    recipes = sorted(str(p) for p in (ROOT / "recipes").glob("*.yaml"))
    if "--recipes" in argv:
        keep = argv[argv.index("--recipes") + 1].split(",")
        recipes = [r for r in recipes if Path(r).stem in keep]
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([sys.executable, "-m", "fabkit", "run", "--quiet", *recipes, "--out", tmp], check=True)
        h = hashes(Path(tmp))
    target.write_text(json.dumps(h, indent=1, sort_keys=True) + "\n")
    print(f"{len(h)} files hashed -> {target}")
    if "--compare" in argv:
        base = json.loads(Path(argv[argv.index("--compare") + 1]).read_text())
        if "--recipes" in argv:
            ran = {k.split("/")[0] for k in h}  # recipe folders, the shared sheet, index.html
            base = {k: v for k, v in base.items() if k.split("/")[0] in ran}
        changed = sorted(k for k in set(base) | set(h) if base.get(k) != h.get(k))
        for k in changed:
            print(f"DIFFERS  {k}")
        print("identical" if not changed else f"{len(changed)} files differ")
        return 1 if changed else 0
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
