"""The ``posplan`` command's ``check`` and ``compile`` (DESIGN.md §10): exit codes 0 and 2,
diagnostics rendered with a caret on stderr and never a traceback, atomic output files.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from posplan import __version__
from posplan.cli.main import main
from posplan.compiler.compile import compile_rules
from posplan.compiler.imports import stdlib_dir
from posplan.compiler.json_io import program_from_json

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "examples" / "paper_rules" / "paper.rules"

GOOD = "no prelude.\nparent(tom, bob).\nchild(C, P) :- parent(P, C).\n"
BAD = "no prelude.\np(X) :- q(Y).\n"
RANKED = """
rule stand_reach [comfort = 3]:
    achieve(Ag, positioned-at(Ag.pelvis, P), [T1, T2])
    => achieve(Ag, positioned-at(Ag.right_hand, P), [T1, T2]).
rule bend_reach [comfort = 1, tags = [bending]]:
    happen(move(Ag, Ag.waist, Ag.right_hand, P), [T1, T2])
    => achieve(Ag, positioned-at(Ag.right_hand, P), [T1, T2]).
profile weak-waist: bending + 10.
"""


@pytest.fixture(autouse=True)
def _no_cache(monkeypatch):
    monkeypatch.setenv("POSPLAN_NO_CACHE", "1")


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


# --- check ---------------------------------------------------------------------------------


def test_check_good_file(write, capsys):
    path = write("good.rules", GOOD)
    code, out, err = run(capsys, "check", path)
    assert (code, err) == (0, "")
    assert out == "ok: 1 file(s), 2 clause(s), 0 primitive(s), 0 warning(s)\n"


def test_check_several_files_with_the_prelude(write, capsys):
    a = write("a.rules", "parent(tom, bob).\n")
    b = write("b.rules", "child(C, P) :- parent(P, C).\n")
    code, out, err = run(capsys, "check", a, b)
    assert (code, err) == (0, "")
    assert re.fullmatch(
        r"ok: 3 file\(s\), 2 clause\(s\), \d+ primitive\(s\), 0 warning\(s\)\n", out
    )


def test_check_with_warnings_exits_0(capsys):
    code, out, err = run(capsys, "check", PAPER)
    assert code == 0
    assert re.fullmatch(
        r"ok: 2 file\(s\), 2 clause\(s\), \d+ primitive\(s\), 1 warning\(s\)\n", out
    )
    lines = err.splitlines()
    assert lines[0] == (
        f"{PAPER}:20:20: warning: the arguments of `within-horizontal-reach/2` look swapped: "
        "argument 1 is a part where a position is declared; read as if written in the "
        "declared order"
    )
    assert (
        lines[1]
        == "   20 |     => achieve(Ag, within-horizontal-reach(Ag.Hand, GoalPos), [T1, T2])."
    )
    assert lines[2].startswith("      |                    ^~~~~")
    assert lines[3].startswith(
        "      = help: declared as within-horizontal-reach(Position: position"
    )


def test_check_errors_exit_2_with_rendered_diagnostics(write, capsys):
    path = write("bad.rules", BAD)
    code, out, err = run(capsys, "check", path)
    assert (code, out) == (2, "")
    header, line, caret, hint = err.splitlines()[:4]
    assert header == f"{path}:2:9: error: unknown predicate `q/1`"
    assert line == "    2 | p(X) :- q(Y)."
    assert caret.startswith("      |         ^~")
    assert hint == "      = help: define it with a rule, or declare it (see docs/language.md)"
    # Errors come before the warnings found on the way, then a count.
    assert err.index("error:") < err.index(f"{path}:2:3: warning: singleton variable `X`")
    assert err.endswith("1 error(s), 2 warning(s)\n")


def test_check_syntax_error(write, capsys):
    path = write("syntax.rules", "p(X :- q.\n")
    code, out, err = run(capsys, "check", path)
    assert (code, out) == (2, "")
    header, line, caret = err.splitlines()[:3]
    assert header.startswith(f"{path}:1:5: error: unexpected `:-`; expected ")
    assert "`)`" in header
    assert (line, caret) == ("    1 | p(X :- q.", "      |     ^~")


def test_check_json(write, capsys):
    path = write("bad.rules", BAD)
    code, out, err = run(capsys, "check", "--json", path)
    assert (code, err) == (2, "")
    diagnostics = json.loads(out)
    assert [(d["severity"], d["code"], d["line"], d["column"]) for d in diagnostics] == [
        ("error", "unknown-predicate", 2, 9),
        ("warning", "singleton", 2, 3),
        ("warning", "singleton", 2, 11),
    ]
    assert diagnostics[0]["path"] == str(path)
    assert diagnostics[0]["message"] == "unknown predicate `q/1`"
    fields = {"severity", "code", "message", "path", "line", "column", "hint", "notes"}
    assert set(diagnostics[0]) == fields


def test_check_json_clean_and_with_warnings(write, capsys):
    assert run(capsys, "check", "--json", write("good.rules", GOOD)) == (0, "[]\n", "")
    code, out, err = run(capsys, "check", "--json", PAPER)
    assert (code, err) == (0, "")
    [warning] = json.loads(out)
    assert (warning["code"], warning["line"], warning["column"]) == ("swapped-arguments", 20, 20)


def test_check_stdlib(capsys):
    standard = sorted(stdlib_dir().glob("*.rules"))
    assert standard, "the standard library has files"
    code, out, err = run(capsys, "check", "--stdlib")
    assert code == 0, err
    assert out.startswith(f"ok: {len(standard)} file(s), ")
    clauses = int(out.split(", ")[1].split()[0])
    code, out, err = run(capsys, "check", "--stdlib", PAPER)
    assert code == 0, err
    # paper.rules adds its two rules to the standard library's clauses.
    assert out.startswith(f"ok: {len(standard) + 1} file(s), {clauses + 2} clause(s), ")


def test_missing_file(tmp_path, capsys):
    missing = tmp_path / "nope.rules"
    for command in ("check", "compile"):
        code, out, err = run(capsys, command, missing)
        assert (code, out) == (2, "")
        assert err == f"error: {missing}: no such file\n"


def test_folder_instead_of_a_file(tmp_path, capsys):
    code, _, err = run(capsys, "check", tmp_path)
    assert code == 2
    assert err == f"error: {tmp_path}: is a folder, not a .rules file\n"


def test_no_files(capsys):
    for command in ("check", "compile"):
        code, out, err = run(capsys, command)
        assert (code, out) == (2, "")
        assert err == "error: name at least one .rules file (or pass --stdlib)\n"


def test_no_arguments_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as info:
        main([])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: posplan")
    assert "the following arguments are required: COMMAND" in err


def test_unknown_command(capsys):
    with pytest.raises(SystemExit) as info:
        main(["chek"])
    assert info.value.code == 2
    assert "invalid choice: 'chek'" in capsys.readouterr().err


def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out == f"posplan {__version__}\n"


def test_caret_marks_the_whole_term(write, capsys):
    path = write("bad.rules", BAD)
    _, _, err = run(capsys, "check", path)
    assert "    2 | p(X) :- q(Y).\n      |         ^~~~\n" in err


# --- compile -------------------------------------------------------------------------------


def test_compile_writes_json_that_reads_back(tmp_path, capsys):
    out_file = tmp_path / "paper.json"
    code, out, err = run(capsys, "compile", PAPER, "-o", out_file)
    assert (code, out) == (0, "")
    assert f"wrote {out_file}: 2 clause(s)" in err
    assert "warning: the arguments of `within-horizontal-reach/2`" in err
    data = json.loads(out_file.read_text(encoding="utf-8"))
    assert data["format"] == "posplan.program/1"
    program = program_from_json(data)
    assert program == compile_rules([str(PAPER)], use_cache=False)
    assert [c.name for c in program.clauses] == ["reach_far", "horizontal_reach"]
    assert [p.name for p in tmp_path.iterdir()] == ["paper.json"], "no temporary file is left"


def test_compile_to_stdout(write, capsys):
    path = write("good.rules", GOOD)
    code, out, err = run(capsys, "compile", path)
    assert (code, err) == (0, "")
    assert out.startswith('{\n "format": "posplan.program/1",\n')
    assert program_from_json(json.loads(out)) == compile_rules([str(path)], use_cache=False)
    code, compact, _ = run(capsys, "compile", "--compact", path, "-o", "-")
    assert code == 0 and compact.count("\n") == 1 and json.loads(compact) == json.loads(out)


def test_compile_with_a_profile(write, tmp_path, capsys):
    path = write("ranked.rules", RANKED)
    out_file = tmp_path / "weak.json"
    assert run(capsys, "compile", path, "--profile", "weak-waist", "-o", out_file)[0] == 0
    program = program_from_json(json.loads(out_file.read_text(encoding="utf-8")))
    assert program.profile_names == ("weak-waist",)
    assert [(c.name, c.comfort) for c in program.clauses] == [
        ("stand_reach", 3.0),
        ("bend_reach", 11.0),
    ]
    goal = program.clauses[0].head
    assert [c.name for c in program.candidates(goal)] == ["stand_reach", "bend_reach"]
    code, out, err = run(capsys, "compile", path, "--profile", "weak-knees", "-o", out_file)
    assert (code, out) == (2, "")
    assert err == "error: unknown profile `weak-knees` (profiles defined: weak-waist)\n"


def test_compile_of_a_broken_file_writes_nothing(write, tmp_path, capsys):
    path = write("bad.rules", BAD)
    out_file = tmp_path / "out.json"
    code, out, err = run(capsys, "compile", path, "-o", out_file, "--prolog", tmp_path / "o.pl")
    assert (code, out) == (2, "")
    assert f"{path}:2:9: error: unknown predicate `q/1`" in err
    assert "    2 | p(X) :- q(Y).\n      |         ^~" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.rules"]


def test_compile_leaves_an_existing_output_untouched(write, tmp_path, capsys):
    path = write("bad.rules", BAD)
    out_file = write("out.json", "previous contents\n")
    assert run(capsys, "compile", path, "-o", out_file)[0] == 2
    assert out_file.read_text(encoding="utf-8") == "previous contents\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.rules", "out.json"]


def test_failed_write_leaves_the_old_file(write, tmp_path, capsys, monkeypatch):
    good = write("good.rules", GOOD)
    out_file = write("out.json", "previous contents\n")

    def broken_replace(src, dst):
        raise KeyboardInterrupt  # as if the user stopped posplan between write and rename

    monkeypatch.setattr(os, "replace", broken_replace)
    code, _, err = run(capsys, "compile", good, "-o", out_file)
    assert (code, err) == (130, "interrupted\n")
    assert out_file.read_text(encoding="utf-8") == "previous contents\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good.rules", "out.json"]


def test_compile_into_a_missing_folder(write, tmp_path, capsys):
    good = write("good.rules", GOOD)
    target = tmp_path / "nowhere" / "out.json"
    code, out, err = run(capsys, "compile", good, "-o", target)
    assert (code, out) == (2, "")
    assert err == f"error: {target}: the folder {target.parent} does not exist\n"


def test_compile_onto_a_folder(write, tmp_path, capsys):
    good = write("good.rules", GOOD)
    folder = tmp_path / "sub"
    folder.mkdir()
    code, _, err = run(capsys, "compile", good, "-o", folder)
    assert code == 2 and str(folder) in err


# --- the console path --------------------------------------------------------------------


def test_python_dash_m(write, tmp_path):
    good, bad = write("good.rules", GOOD), write("bad.rules", BAD)
    env = dict(os.environ, POSPLAN_NO_CACHE="1")

    def posplan(*args):
        return subprocess.run(
            [sys.executable, "-m", "posplan.cli.entry", *map(str, args)],
            capture_output=True,
            text=True,
            env=env,
            timeout=60,
        )

    done = posplan("check", good)
    ok = "ok: 1 file(s), 2 clause(s), 0 primitive(s), 0 warning(s)\n"
    assert (done.returncode, done.stdout, done.stderr) == (0, ok, "")
    done = posplan("check", bad)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.startswith(f"{bad}:2:9: error: unknown predicate `q/1`\n")
    assert "Traceback" not in done.stderr
    done = posplan()
    assert done.returncode == 2 and done.stderr.startswith("usage: posplan")


def test_written_files_get_the_usual_mode(tmp_path, capsys):
    out = tmp_path / "program.json"
    old = os.umask(0o022)
    try:
        assert main(["compile", str(PAPER), "-o", str(out)]) == 0
    finally:
        os.umask(old)
    assert out.stat().st_mode & 0o777 == 0o644
    out.chmod(0o600)
    assert main(["compile", str(PAPER), "-o", str(out)]) == 0
    assert out.stat().st_mode & 0o777 == 0o600  # an existing file keeps its mode


def test_fmt_write_through_a_symlink_keeps_the_link(tmp_path):
    real = tmp_path / "real.rules"
    real.write_text("p(a)  :-   q( a ).\nq(a).\n", encoding="utf-8")
    link = tmp_path / "link.rules"
    link.symlink_to(real)
    assert main(["fmt", "--write", str(link)]) == 0
    assert link.is_symlink()
    assert real.read_text(encoding="utf-8") == "p(a) :- q(a).\nq(a).\n"
