"""The code base stays lint-clean: ruff, configured in pyproject.toml, reports nothing."""

import shutil
import subprocess

import pytest
from helpers import ROOT


@pytest.mark.skipif(shutil.which("ruff") is None, reason="ruff is not installed (dev extra)")
def test_ruff_check_is_clean():
    proc = subprocess.run(
        ["ruff", "check", "--output-format", "concise", "src", "tests", "scripts"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
