"""Copy trained models into models/ and record them in models/MANIFEST.json.

    python scripts/manifest.py --commit SHA --run NAME=RUN_ZIP "COMMAND" ["COMMAND" ...] [--run ...]

Each shipped zip gets the exact command(s) that made it, the seed, the timesteps, the training wall time read
from its own corridorsb3.json, the commit it was trained from and its sha256.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commit", required=True)
    parser.add_argument("--run", nargs="+", action="append", required=True, metavar="NAME=ZIP COMMAND")
    args = parser.parse_args()
    sys.path.insert(0, str(ROOT))
    from corridorsb3.fileio import atomic_path
    from corridorsb3.modelio import read_meta

    manifest_path = ROOT / "models" / "MANIFEST.json"
    manifest = json.loads(manifest_path.read_text()) if manifest_path.exists() else {}
    for name_zip, *commands in args.run:
        name, src = name_zip.split("=", 1)
        meta = read_meta(src)
        dst = ROOT / "models" / f"{name}.zip"
        with atomic_path(dst, suffix=".zip") as tmp:
            shutil.copyfile(src, tmp)
        manifest[name] = {
            "path": f"models/{name}.zip", "scenario": meta["scenario"], "commands": commands,
            "seed": meta["seed"], "timesteps": meta["timesteps"], "wall_time_s": meta["wall_time_s"],
            "commit": args.commit, "sha256": hashlib.sha256(dst.read_bytes()).hexdigest(),
            "selected_by": "best periodic evaluation during training (success % + conformance %, on the "
                           "training-evaluation seed stream, never the `eval --seed` stream)"
            if meta.get("eval_score") is not None else "end of training",
        }
    with atomic_path(manifest_path, suffix=".json") as tmp:
        tmp.write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    print(f"wrote {manifest_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
