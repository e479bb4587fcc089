"""Ctrl-C and SIGTERM: one line, exit 130 or 143, no traceback, and nothing left behind
(DESIGN.md §10–11), through the console script as installed (pyproject's entry point)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

from posplan.cli import interrupts
from posplan.cli.main import build_parser

ROOT = Path(__file__).resolve().parents[2]
FLOOR = ROOT / "examples" / "floor_object" / "task.toml"


def console_script() -> list[str]:
    """The command the installed ``posplan`` script runs, read from pyproject.toml (the
    wrapper pip writes imports the entry point's module, then calls it).
    """
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    module, func = scripts["posplan"].split(":")
    code = f"import sys; from {module} import {func}; sys.exit({func}())"
    return [sys.executable, "-c", code]


def start(args: list[str], cwd: Path) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(
        [*console_script(), *args],
        cwd=cwd,
        env=env,
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )


def test_the_console_script_is_the_small_entry_module():
    # The entry point must not import the command line before its handling is in place.
    run = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", "import posplan.cli.entry"],
        capture_output=True,
        text=True,
        check=True,
    )
    imported = {line.split("|")[-1].strip() for line in run.stderr.splitlines()}
    assert "posplan.cli.entry" in imported
    assert {"posplan.cli.main", "posplan.compiler", "lark", "numpy"}.isdisjoint(imported)
    assert console_script()[-1].startswith("import sys; from posplan.cli.entry import main")


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.4, 0.8, 1.5, 3.0, 5.0])
def test_ctrl_c_at_any_moment_prints_one_line_and_exits_130(tmp_path, delay):
    # The delays fall in the imports of posplan.cli.main, of the planner's libraries, in
    # planning itself (the demo's plan takes some seconds) and in the plan's execution: the
    # demo as a user runs it, executed.
    proc = start(["demo", "--out", str(tmp_path / "out")], tmp_path)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    if proc.returncode == 0:
        # On a fast machine the demo may be done before the signal: then it is whole (its
        # motion executed whole, or stopped with a warning: exit 0 either way).
        assert {"plan.json", "chart.svg", "keyframe-0.png"} <= {
            p.name for p in (tmp_path / "out").iterdir()
        }
        assert "Traceback" not in stderr
        return
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert stderr.splitlines()[-1] == "interrupted"
    assert not (tmp_path / "out").exists()
    assert [p.name for p in tmp_path.iterdir()] == []


#: The SIGTERM tests plan without executing: they are about a signal while the files are
#: written, which comes after execution, and executing would add its seconds (some ten for
#: this task) to each run without changing what is tested.
PLAN_ONLY = ["plan", str(FLOOR), "--no-execute"]


@pytest.mark.slow
def test_sigterm_while_writing_leaves_no_staging_folder_and_no_partial_output(tmp_path):
    out = tmp_path / "out"
    proc = start([*PLAN_ONLY, "--out", str(out)], tmp_path)
    assert proc.stderr is not None
    seen = []
    for line in proc.stderr:  # progress, line by line, until the files are being written
        seen.append(line)
        if "writing" in line:
            break
    proc.send_signal(signal.SIGTERM)
    _, rest = proc.communicate(timeout=120)
    stderr = "".join(seen) + rest
    assert any("writing" in line for line in seen), stderr
    assert proc.returncode == 143, stderr
    assert "Traceback" not in stderr and stderr.splitlines()[-1] == "terminated"
    # Nothing beside --out, and --out (new in this run) not created.
    assert [p.name for p in tmp_path.iterdir()] == []


@pytest.mark.slow
def test_sigterm_on_a_rerun_keeps_the_old_plan_whole(tmp_path):
    out = tmp_path / "out"
    first = subprocess.run(
        [*console_script(), *PLAN_ONLY, "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert first.returncode == 0, first.stderr
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    proc = start([*PLAN_ONLY, "--out", str(out)], tmp_path)
    assert proc.stderr is not None
    for line in proc.stderr:
        if "writing" in line:
            break
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 143, stderr
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


SWALLOWING_MODULE = """
import os, signal, time
swallowed = False
try:  # as trimesh imports its optional parts
    os.kill(os.getpid(), signal.{name})
    time.sleep(0.05)
except BaseException:
    swallowed = True
"""


@pytest.mark.parametrize(
    ("name", "raised"), [("SIGINT", KeyboardInterrupt), ("SIGTERM", interrupts.Terminated)]
)
def test_a_signal_during_a_swallowing_import_is_raised_once_the_module_is_whole(
    tmp_path, monkeypatch, name, raised
):
    (tmp_path / "swallows_signals.py").write_text(SWALLOWING_MODULE.format(name=name))
    monkeypatch.syspath_prepend(str(tmp_path))
    interrupts.install_handlers()
    try:
        with pytest.raises(raised) as caught:
            interrupts.import_uninterrupted(["json", "swallows_signals"])
        assert type(caught.value) is raised
        assert sys.modules["swallows_signals"].swallowed is False
        # The handlers are back: a later signal interrupts at once.
        with pytest.raises(raised):
            os.kill(os.getpid(), getattr(signal, name))
            time.sleep(1)
    finally:
        sys.modules.pop("swallows_signals", None)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def test_without_a_signal_the_deferred_imports_just_import(tmp_path, monkeypatch):
    (tmp_path / "quiet_module.py").write_text("VALUE = 7\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    before = signal.getsignal(signal.SIGINT)
    interrupts.import_uninterrupted(["quiet_module"])
    assert sys.modules.pop("quiet_module").VALUE == 7
    assert signal.getsignal(signal.SIGINT) is before


def test_the_commands_that_read_scenes_import_trimesh_before_they_run():
    parser = build_parser()
    for argv in (
        ["plan", "t.toml", "--out", "o"],
        ["demo"],
        ["explain", "t.toml"],
        ["scene", "t.toml"],
    ):
        assert parser.parse_args(argv).libraries == ("trimesh",), argv
    assert parser.parse_args(["check", "a.rules"]).libraries == ()


FINALISED = """
import sys
import time
from posplan.cli import interrupts

interrupts.install_handlers()


class Finalised:
    def __del__(self):  # a signal that arrives while a library's object is finalised
        raise interrupts.Terminated


try:
    Finalised()  # dropped at once: its finaliser's exception cannot propagate
    time.sleep(5.0)  # the program goes on with its work
except interrupts.Terminated:
    print("terminated in the program's own code")
    sys.exit(143)
print("the interruption was lost")
"""


def test_an_interruption_raised_in_a_finaliser_is_delivered_again() -> None:
    done = subprocess.run(
        [sys.executable, "-c", FINALISED], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 143, done.stdout + done.stderr
    assert done.stdout.strip() == "terminated in the program's own code"
    assert "Exception ignored" not in done.stderr
