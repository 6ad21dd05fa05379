import json
import subprocess
import sys

import pytest
from helpers import bundled

from planargrasp.cli import main


def test_sample_writes_json_and_plot(tmp_path, capsys):
    out_json, out_png = tmp_path / "c.json", tmp_path / "c.png"
    rc = main(
        [
            "sample",
            bundled("plate-with-hole.wkt"),
            "--count",
            "40",
            "--json",
            str(out_json),
            "--plot",
            str(out_png),
        ]
    )
    assert rc == 0
    text = capsys.readouterr().out
    assert "40 contacts" in text and "1 hole(s)" in text
    data = json.loads(out_json.read_text())
    assert len(data["contacts"]["points"]) == 40 and data["shape"]["holes"] == 1
    assert "conventions" in data and data["shape"]["key"]
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_failure_is_one_line_and_exit_1(tmp_path, capsys):
    rc = main(["sample", str(tmp_path / "missing.wkt")])
    err = capsys.readouterr().err
    assert rc == 1
    assert err.count("\n") == 1 and "missing.wkt" in err and "no such file" in err


def test_self_intersection_message_and_repair_flag(tmp_path, capsys):
    path = tmp_path / "bowtie.wkt"
    path.write_text("POLYGON ((0 0, 2 2, 2 0, 0 2, 0 0))")
    assert main(["sample", str(path)]) == 1
    assert "--repair" in capsys.readouterr().err
    assert main(["sample", str(path), "--repair", "--count", "8"]) == 0


@pytest.mark.parametrize(
    "argv", [["sample"], ["sample", "x.wkt", "--count", "3", "--spacing", "1"], ["nonsense"], []]
)
def test_usage_errors_exit_2(argv):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2


@pytest.mark.parametrize("sub", [[], ["sample"]])
def test_help_is_complete(sub, capsys):
    with pytest.raises(SystemExit) as info:
        main([*sub, "--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    assert "usage: planargrasp" in text
    if sub == ["sample"]:
        for flag in ("--count", "--spacing", "--plot", "--json", "--repair", "--part"):
            assert flag in text


def test_console_script_runs():
    proc = subprocess.run(
        [sys.executable, "-m", "planargrasp.cli", "--version"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0 and proc.stdout.startswith("planargrasp ")
