"""``report --compare SPEC``: the other plans of a compare page, from records or from options.

A SPEC is either a ``planargrasp plan --json`` record (a ``.json`` file) or the options that
change: ``NAME=VALUE`` tokens, each the flag ``--NAME VALUE`` added to the command's own
options (``mu=0.3``, ``gripper=jaw.json``, ``gripper=jaw max-opening=60``), a bare ``NAME``
a switch, commas between several values (``center=1,2``), and ``~NAME`` to drop the
command's own ``--NAME`` (``'~count gripper=jaw max-opening=60'``: a jaw samples no contacts).
Every plan is checked to be of the command's part, in its units; an error names the SPEC.
"""

from __future__ import annotations

import json
import shlex
from pathlib import Path

from planargrasp.errors import InputError, PlanarGraspError

__all__ = ["MAX_COMPARE", "compare_argv", "compared_plans"]

#: At most this many --compare: four plans side by side.
MAX_COMPARE = 3

#: Options that say what to write or which part, not how to plan: not in a SPEC.
_NOT_IN_SPEC = ("out", "format", "compare", "part", "shape")


def _without(argv: list[str], flag: str, nargs: int | None = None) -> list[str]:
    """Return ``argv`` without ``flag`` and its values (``nargs`` of them, or up to a flag)."""
    out, skip = [], 0
    for a in argv:
        if skip and (nargs is not None or not a.startswith("--")):
            skip -= 1
        elif a == flag:
            skip = nargs if nargs is not None else len(argv)
        elif not a.startswith(flag + "="):
            skip = 0
            out.append(a)
    return out


def compare_argv(argv: list[str], spec: str) -> list[str]:
    """Return the command line of the plan a SPEC of options describes.

    Parameters
    ----------
    argv : list of str
        The ``planargrasp report ...`` command line (without the program's name).
    spec : str
        ``NAME=VALUE`` tokens, bare ``NAME`` switches, ``~NAME`` to drop ``--NAME``.

    Returns
    -------
    list of str
        ``argv`` without its ``--compare`` options (and the dropped ones), then the SPEC's
        flags (later flags win).

    Examples
    --------
    >>> compare_argv(["report", "a.svg", "--mu", "0.5", "--compare", "mu=0.3"],
    ...              "mu=0.3 center=1,2 no-prune")
    ['report', 'a.svg', '--mu', '0.5', '--mu', '0.3', '--center', '1', '2', '--no-prune']
    >>> compare_argv(["report", "a.svg", "--count", "24", "--top", "5"], "~count fingers=2")
    ['report', 'a.svg', '--top', '5', '--fingers', '2']
    """
    try:
        tokens = shlex.split(spec)
    except ValueError as exc:
        raise InputError(f"--compare {spec!r}: {exc}") from None
    if not tokens:
        raise InputError(f"--compare {spec!r}: give a plan record (FILE.json) or NAME=VALUE")
    argv, extra = _without(argv, "--compare", 1), []
    for token in tokens:
        if token.startswith("~"):
            argv = _without(argv, "--" + token[1:].replace("_", "-"))
            continue
        name, eq, value = token.partition("=")
        name = name.lstrip("-").replace("_", "-")
        if not name or (eq and value == ""):
            raise InputError(f"--compare {spec!r}: {token!r} is not NAME=VALUE")
        if name in _NOT_IN_SPEC:
            raise InputError(f"--compare {spec!r}: --{name} is not a plan option")
        extra.append(f"--{name}")
        if eq:
            extra += value.split(",")
    return argv + extra


def _record(spec: str):
    """Read a ``plan --json`` record of one part."""
    from planargrasp.results import Plan

    path = Path(spec)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(f"--compare {spec}: cannot read a plan record ({exc})") from None
    if isinstance(data, dict) and "plans" in data:
        raise InputError(f"--compare {spec}: {len(data['plans'])} plans (of a sheet); give "
                         "the record of one part (`plan --part N --json`)")  # fmt: skip
    try:
        plan = Plan.from_json(data)
    except PlanarGraspError as exc:
        raise InputError(f"--compare {spec}: {exc}") from None
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise InputError(f"--compare {spec}: not a `planargrasp plan --json` record "
                         f"({type(exc).__name__}: {exc})") from None  # fmt: skip
    if plan.shape is None:
        raise InputError(f"--compare {spec}: the record has no part")
    return plan


def compared_plans(args, plan_of) -> list:
    """Return the plans of ``args.compare``, each checked to be of the part ``args`` loads.

    Parameters
    ----------
    args : argparse.Namespace
        The ``report`` command's arguments, with ``argv`` and ``parser`` (set by ``main``).
    plan_of : callable
        ``plan_of(args)`` plans the part of a command line's arguments (one plan).

    Returns
    -------
    list of Plan
        One per SPEC, in the order given.
    """
    specs = args.compare
    if len(specs) > MAX_COMPARE:
        raise InputError(f"--compare: at most {MAX_COMPARE} (four plans side by side), "
                         f"got {len(specs)}")  # fmt: skip
    plans = []
    for spec in specs:
        if "=" not in spec and spec.lower().endswith(".json"):
            plans.append(_record(spec))
            continue
        other = args.parser.parse_args(compare_argv(args.argv, spec))
        other.argv, other.parser, other.compare = args.argv, args.parser, None
        try:
            plans.append(plan_of(other))
        except InputError as exc:
            raise InputError(f"--compare {spec!r}: {exc}") from None
    return plans
