"""Copy trained models into models/ and record them in models/MANIFEST.json.

    python scripts/manifest.py SPEC.json

SPEC.json maps each model name to ``{"zip": RUN_ZIP, "stages": [{"commit": SHA, "command": "..."}, ...],
"selected_by": "...", "selection": [...], "reproduce": "..."}`` (the last two optional): the stages are the
commands, in order, that made the zip (a curriculum resumes the previous stage), each with the commit it ran from.
Each shipped zip gets those stages, the seed, the timesteps, the training wall time of all its stages read from its
own corridorsb3.json, the commit of its last stage and its sha256, and the aircraft preset and setting it flies. A
name with a folder (``authors-code/single``) ships in that folder of models/. Models the spec does not name keep
their entries.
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
    parser.add_argument("spec")
    args = parser.parse_args()
    sys.path.insert(0, str(ROOT))
    from corridorsb3.fileio import atomic_path
    from corridorsb3.learn.modelio import model_env, read_card

    spec = json.loads(Path(args.spec).read_text())
    manifest_path = ROOT / "models" / "MANIFEST.json"
    manifest = json.loads(manifest_path.read_text()) if manifest_path.exists() else {}
    for name, entry in spec.items():
        src, stages = entry["zip"], entry["stages"]
        if not stages or not all({"commit", "command"} <= set(s) for s in stages):
            raise SystemExit(f"{name}: every stage needs a commit and a command")
        card = read_card(src)
        dst = ROOT / "models" / f"{name}.zip"   # a name like authors-code/single goes in a subfolder
        dst.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(dst, suffix=".zip") as tmp:
            shutil.copyfile(src, tmp)
        manifest[name] = {
            "path": f"models/{name}.zip", "scenario": card.scenario, "stages": stages,
            "commands": [s["command"] for s in stages], "commit": stages[-1]["commit"],
            "seed": card.seed, "timesteps": card.timesteps, "wall_time_s": card.wall_time_s,
            "n_agents": card.n_agents, "aircraft": card.aircraft_preset or "paper",
            "setting": model_env(card).setting(), "sha256": hashlib.sha256(dst.read_bytes()).hexdigest(),
            "selected_by": entry["selected_by"],
            # The select commands that picked the zip, and for a zip cut by --max-minutes the command that stops
            # at the same agent-step on any machine (--stop-at-timesteps).
            **{k: entry[k] for k in ("selection", "reproduce") if k in entry},
        }
    with atomic_path(manifest_path, suffix=".json") as tmp:
        tmp.write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    print(f"wrote {manifest_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
