import argparse
import csv
import dataclasses
import json
import math
import subprocess
import sys

import pytest
from helpers import bundled, run_cli

from planargrasp.cli import build_parser, main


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
    assert "40 contacts" in text and "1 hole," in text and "1 part," in text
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


def _parsers(parser):
    """The parser and every subcommand parser under it."""
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _parsers(sub)


def test_no_parser_takes_abbreviations():
    parsers = list(_parsers(build_parser()))
    assert len(parsers) >= 9 and all(not p.allow_abbrev for p in parsers)


@pytest.mark.parametrize("flag", ["--friction", "--fric", "--frict", "--fing", "--mu-"])
def test_abbreviated_flags_are_usage_errors(flag, capsys):
    assert run_cli(["plan", bundled("square.geojson"), flag, "0.5"]) == 2
    assert "unrecognized arguments" in capsys.readouterr().err


def test_friction_angle_and_errors_name_the_flag(tmp_path, capsys):
    out = tmp_path / "p.json"
    argv = ["plan", bundled("square.geojson"), "--count", 12, "--fingers", 2]
    assert run_cli([*argv, "--friction-angle", 30, "--json", out]) == 0
    assert json.loads(out.read_text())["params"]["mu"] == math.tan(math.radians(30))
    capsys.readouterr()
    for bad, flag in ((["--mu", "-1"], "--mu"), (["--top", "0"], "--top"),
                      (["--friction-angle", "95"], "--friction-angle"),
                      (["--corner-angle", "200"], "--corner-angle")):  # fmt: skip
        assert run_cli([*argv, *bad]) == 1
        err = capsys.readouterr().err
        assert err.startswith(f"planargrasp: error: {flag}: expected") and err.count("\n") == 1


def test_every_search_option_has_its_flag_everywhere():
    """The flags come from PlanParams: plan, report, db build (a grid) and db top all take them."""
    from planargrasp.params import PlanParams

    parsers = {p.prog.split(" ", 1)[1]: p for p in _parsers(build_parser()) if " " in p.prog}
    for name in ("plan", "report", "db build", "db top"):
        flags = {s for a in parsers[name]._actions for s in a.option_strings}
        for f in dataclasses.fields(PlanParams):
            per_part = not f.metadata["database"]
            wanted = not (per_part and name.startswith("db"))
            assert (f.metadata["cli"]["flag"] in flags) == wanted, (name, f.name)
        loading = {"--input-format", "--part", "--repair", "--units", "--stroke", "--layer",
                   "--axis", "--height"}  # fmt: skip
        assert loading <= flags, name
    assert {"--input-format", "--layer"} <= {
        s for a in parsers["sample"]._actions for s in a.option_strings
    }


def test_csv_has_one_row_per_grasp_from_the_record(tmp_path):
    out, js = tmp_path / "p.csv", tmp_path / "p.json"
    argv = ["plan", bundled("star.wkt"), "--count", 20, "--top", 4, "--csv", out, "--json", js]
    assert run_cli(argv) == 0
    rows = list(csv.DictReader(out.read_text().splitlines()))
    record = json.loads(js.read_text())["grasps"]
    assert len(rows) == len(record) == 4
    for row, rec in zip(rows, record, strict=True):
        assert float(row["epsilon"]) == rec["epsilon"] and int(row["i2"]) == rec["indices"][2]
        assert float(row["s1"]) == rec["s"][1] and row["force_closure"] == "1"


@pytest.mark.parametrize("rank_by", ["epsilon", "min_friction"])
def test_mu_is_validated_once_on_its_way_to_the_kernel(monkeypatch, rank_by, capsys):
    """PlanParams checks mu; plan and the kernel trust the validated carrier."""
    import sys

    from planargrasp import _checks, params

    calls = []
    check, as_mu = params._CHECKS["mu"], _checks.as_mu
    monkeypatch.setitem(params._CHECKS, "mu", lambda n, v: calls.append(n) or check(n, v))
    counted = lambda *a, **k: calls.append("kernel") or as_mu(*a, **k)  # noqa: E731
    for name, mod in list(sys.modules.items()):  # every module that took the kernel's check
        if name.startswith("planargrasp") and getattr(mod, "as_mu", None) is as_mu:
            monkeypatch.setattr(mod, "as_mu", counted)
    argv = ["plan", bundled("square.geojson"), "--mu", "0.4", "--count", 12, "--rank-by", rank_by]
    assert run_cli(argv) == 0
    assert calls == ["mu"]


def test_distinct_flag_groups_point_fingers_and_is_refused_for_a_jaw(tmp_path, capsys):
    part = tmp_path / "ell.wkt"
    part.write_text("POLYGON ((0 0, 60 0, 60 20, 20 20, 20 50, 0 50, 0 0))")
    base = ["plan", part, "--fingers", 3, "--count", 24, "--top", 5]
    plain, grouped = tmp_path / "plain.json", tmp_path / "grouped.json"
    assert run_cli([*base, "--json", plain]) == 0
    assert run_cli([*base, "--distinct", "--json", grouped]) == 0
    got = {p: json.loads(p.read_text()) for p in (plain, grouped)}
    assert got[grouped]["params"]["distinct"] is True and got[plain]["params"]["distinct"] is False
    edges = {p: [tuple(sorted(got[p]["contacts"]["edge"][i] for i in r["indices"]))
                 for r in got[p]["grasps"]] for p in got}  # fmt: skip
    assert len(set(edges[grouped])) == 5 and len(set(edges[plain])) < 5
    capsys.readouterr()
    assert run_cli([*base[:2], "--gripper", "jaw", "--max-opening", 80, "--distinct"]) == 1
    assert "--distinct: does not apply to a parallel jaw" in capsys.readouterr().err
    assert run_cli(["plan", "--help"]) == 0
    assert "--distinct" in capsys.readouterr().out


# -- start-up and noise --------------------------------------------------------------------


def test_python_dash_m_planargrasp_runs_the_command_line():
    done = subprocess.run([sys.executable, "-m", "planargrasp", "--version"],
                          capture_output=True, text=True, check=False)  # fmt: skip
    assert done.returncode == 0 and done.stdout.startswith("planargrasp ")


def test_a_drawing_loads_without_the_mesh_reader():
    """trimesh (and scipy) load only when a file needs them: import and DXF stay light."""
    code = ("import sys, planargrasp as pg; a = sorted({'trimesh', 'scipy'} & set(sys.modules)); "
            f"pg.load({bundled('flange.dxf')!r}); print(a, 'trimesh' in sys.modules)")  # fmt: skip
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)  # fmt: skip
    assert done.stdout.split() == ["[]", "False"]


@pytest.fixture
def slow_load(monkeypatch):
    """Every load takes 0.2 s and the slow-load note comes after 0.01 s."""
    import time

    from planargrasp import shape as shape_module
    from planargrasp.cli import _commands

    real = shape_module.load

    def slow(*args, **kwargs):
        time.sleep(0.2)
        return real(*args, **kwargs)

    monkeypatch.setattr(shape_module, "load", slow)
    monkeypatch.setattr(_commands, "SLOW_LOAD_SECONDS", 0.01)


@pytest.mark.parametrize(("tty", "quiet", "lines"), [(False, False, 0), (True, False, 1),
                                                      (True, True, 0)])  # fmt: skip
def test_a_slow_load_says_so_once_and_only_on_a_terminal(slow_load, tty, quiet, lines,
                                                          monkeypatch, capsys):  # fmt: skip
    monkeypatch.setattr(sys.stderr, "isatty", lambda: tty)
    argv = ["plan", bundled("square.geojson"), "--fingers", 2, "--count", 8, "--top", 1]
    assert run_cli([*argv, *(["--quiet"] if quiet else [])]) == 0
    err = capsys.readouterr().err
    assert err.count("loading") == lines and err.count("\n") == lines


def test_plan_quiet_prints_nothing_on_stderr_but_errors(tmp_path, capsys):
    argv = ["plan", bundled("square.geojson"), "--fingers", 2, "--count", 8, "--top", 1,
            "--json", "-"]  # fmt: skip
    assert run_cli(argv) == 0
    assert "contact sets" in capsys.readouterr().err  # the table, on stderr
    assert run_cli([*argv, "--quiet"]) == 0
    got = capsys.readouterr()
    assert got.err == "" and json.loads(got.out)["grasps"]
    assert run_cli(["plan", tmp_path / "missing.wkt", "--quiet"]) == 1
    assert "missing.wkt" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("flags", "said"),
    [(["--mu-range", 0.5, 0.2], "--mu-range: expected 0 <= LO <= HI, got 0.5 0.2"),
     (["--pose-sigma", 1, -1, 2, "--pfc", 8],
      "--pose-sigma: expected three finite standard deviations >= 0, got 1 -1 2"),
     (["--center-of-mass", "nan", 0, "--mass", 1],
      "--center-of-mass x: expected a finite number, got nan")],
)  # fmt: skip
def test_messages_name_the_flag_and_show_values_as_typed(flags, said, capsys):
    assert run_cli(["plan", bundled("square.geojson"), *flags]) == 1
    assert capsys.readouterr().err == f"planargrasp: error: {said}\n"


def test_a_jaw_that_opens_too_little_for_the_part_says_so(capsys):
    assert run_cli(["plan", bundled("square.geojson"), "--gripper", "jaw", "--max-opening",
                    0.01]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "no jaw opening fits" in out and "no force-closure grasp found" in out
