"""Shared by the benchmark scripts: run one configuration in a fresh process, read its JSON."""

from __future__ import annotations

import json
import os
import subprocess
import sys


def run_json(script: str, args: list[str]) -> dict:
    """Run ``python script args`` in a fresh process; return the JSON of its last stdout line.

    A fresh process per configuration keeps its peak resident memory and the kernel's caches
    its own.
    """
    cmd = [sys.executable, script, *args]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, env=os.environ)
    return json.loads(out.stdout.strip().splitlines()[-1])
