"""Shared helpers of the benchmark scripts: machine facts and atomic JSON output."""

from __future__ import annotations

import datetime as dt
import json
import os
import platform
import sys
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def machine() -> dict:
    return {"date": dt.date.today().isoformat(), "python": platform.python_version(),
            "cpu_count": os.cpu_count(), "platform": platform.platform(), "argv": sys.argv}


def write(name: str, doc: dict) -> Path:
    from corridorsb3.fileio import atomic_path

    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / f"{name}.json"
    with atomic_path(path, suffix=".json") as tmp:
        tmp.write_text(json.dumps({"machine": machine(), **doc}, indent=2) + "\n")
    print(f"wrote {path}")
    return path
