"""Test helpers: where the bundled shapes are, and running the command line in-process."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: The bundled shapes (``shapes/``), whatever the working directory.
SHAPES = ROOT / "shapes"

#: Files written by planargrasp 0.1.0 (see ``tests/data/v0.1.0/README.md``).
V010 = ROOT / "tests" / "data" / "v0.1.0"


def bundled(name: str) -> str:
    """The path of a bundled shape, as a string (for command lines)."""
    return str(SHAPES / name)


def run_cli(argv) -> int:
    """Run ``planargrasp ARGV`` like the console script; return the exit code (2 for usage)."""
    from planargrasp.cli import main

    try:
        return main([str(a) for a in argv])
    except SystemExit as exc:
        return exc.code


def crash_on(task):
    """A pool task for the crash-isolation tests: dies of SIGSEGV on ``"crash"``."""
    import os
    import signal

    if task == "crash":
        os.kill(os.getpid(), signal.SIGSEGV)
    if task == "raise":
        raise ValueError("a Python error")
    return task.upper()
