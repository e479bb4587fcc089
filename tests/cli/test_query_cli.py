"""``posplan query FILE... GOAL`` (paper §3.1: queries answered against the rules): one line
per solution in Prolog's order, ``--json``, ``--max``, the budgets, and exit codes 0 (a
solution), 1 (none) and 2 (bad input or an exhausted budget) with the error on stderr and
never a traceback.
"""

from __future__ import annotations

import json

import pytest

from posplan.cli.main import main

APP = "no prelude.\napp([], L, L).\napp([H|T], L, [H|R]) :- app(T, L, R).\nloop :- loop.\n"
FACTS = "no prelude.\np(1).\np(2).\nname('hello world').\nname(\"str\").\n"
FACTS += "q(1).\nq(X) :- X is 1 / 0.\n"
# Ten digits chosen ten times over: 10^10 shallow choices, so only the clock can stop it.
DIGITS = "no prelude.\n" + "".join(f"d({i}).\n" for i in range(10))
DIGITS += "r :- d(A), d(B), d(C), d(D), d(E), d(F), d(G), d(H), d(I), d(J),\n"
DIGITS += "    A + B + C + D + E + F + G + H + I + J < 0.\n"
PLANNING = """
rule stand_reach [comfort = 3]:
    achieve(Ag, positioned-at(Ag.pelvis, P), [T1, T2])
    => achieve(Ag, positioned-at(Ag.right_hand, P), [T1, T2]).
helper(1).
"""


pytestmark = pytest.mark.usefixtures("keep_recursion_limit")


def run(capsys, *argv):
    code = main(["query", *(str(a) for a in argv)])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


# --- answers -----------------------------------------------------------------------------


def test_solutions_print_one_line_each_in_prolog_order(write, capsys):
    code, out, err = run(capsys, write("app.rules", APP), "app(X, Y, [1, 2])")
    assert (code, err) == (0, "")
    assert out == "X = [], Y = [1,2]\nX = [1], Y = [2]\nX = [1,2], Y = []\n"


def test_values_are_written_as_prolog_terms(write, capsys):
    code, out, _ = run(capsys, write("f.rules", FACTS), "name(N)")
    assert (code, out) == (0, "N = 'hello world'\nN = \"str\"\n")
    code, out, _ = run(capsys, write("f.rules", FACTS), "X = f(Y, Y, _)")
    assert (code, out) == (0, "X = f(_A,_A,_B), Y = _A\n")


def test_a_goal_without_variables_prints_true_per_solution(write, capsys):
    path = write("f.rules", FACTS)
    assert run(capsys, path, "p(2)") == (0, "true\n", "")
    assert run(capsys, path, "p(_)") == (0, "true\ntrue\n", "")


def test_no_solution_prints_false_and_exits_1(write, capsys):
    path = write("f.rules", FACTS)
    assert run(capsys, path, "p(3)") == (1, "false\n", "")
    assert run(capsys, path, "p(X), X > 5") == (1, "false\n", "")


def test_json_prints_one_object_per_solution_in_first_occurrence_order(write, capsys):
    code, out, err = run(capsys, "--json", write("app.rules", APP), "app(Y, X, [1, 2])")
    assert (code, err) == (0, "")
    rows = [json.loads(line) for line in out.splitlines()]
    assert rows == [{"Y": "[]", "X": "[1,2]"}, {"Y": "[1]", "X": "[2]"}, {"Y": "[1,2]", "X": "[]"}]
    assert [list(r) for r in rows] == [["Y", "X"]] * 3
    code, out, _ = run(capsys, "--json", write("app.rules", APP), "app(_, Z, [1])")
    assert code == 0
    assert [json.loads(line) for line in out.splitlines()] == [{"Z": "[1]"}, {"Z": "[]"}]


def test_json_without_variables_or_solutions(write, capsys):
    path = write("f.rules", FACTS)
    assert run(capsys, "--json", path, "p(1)") == (0, "{}\n", "")
    assert run(capsys, "--json", path, "p(7)") == (1, "", "")


def test_max_stops_after_that_many_solutions(write, capsys):
    code, out, _ = run(capsys, "--max", "2", write("app.rules", APP), "app(X, Y, [1, 2, 3])")
    assert (code, out) == (0, "X = [], Y = [1,2,3]\nX = [1], Y = [2,3]\n")
    # It does not look for the next one: the second clause of q/1 would divide by zero.
    assert run(capsys, "--max", "1", write("f.rules", FACTS), "q(X)") == (0, "X = 1\n", "")


def test_a_query_over_several_files(write, capsys):
    a = write("a.rules", APP)
    b = write("b.rules", "no prelude.\n:- dynamic app/3.\nsplit(X, Y) :- app(X, Y, [a, b]).\n")
    code, out, err = run(capsys, a, b, "split(X, [b])")
    assert (code, out, err) == (0, "X = [a]\n", "")


def test_a_goal_ending_in_a_full_stop(write, capsys):
    assert run(capsys, write("f.rules", FACTS), "p(X).") == (0, "X = 1\nX = 2\n", "")
    assert run(capsys, write("f.rules", FACTS), "  p(X), X > 1 .  ") == (0, "X = 2\n", "")


# --- bad input ---------------------------------------------------------------------------


def test_a_syntax_error_in_the_goal_points_into_the_goal(write, capsys):
    code, out, err = run(capsys, write("f.rules", FACTS), "p(X) q")
    assert (code, out) == (2, "")
    lines = err.splitlines()
    assert lines[0].startswith("<goal>:1:6: error: unexpected `q`")
    assert lines[1:3] == ["    1 | p(X) q", "      |      ^"]


def test_an_unclosed_parenthesis_in_the_goal(write, capsys):
    code, _, err = run(capsys, write("f.rules", FACTS), "p(X")
    assert code == 2
    assert err.startswith("<goal>:1:2: error: this `(` is not closed")
    assert "    1 | p(X\n      |  ^\n" in err


def test_an_unknown_predicate_in_the_goal_is_named(write, capsys):
    code, out, err = run(capsys, write("f.rules", FACTS), "p(X), nope(X)")
    assert (code, out) == (2, "")
    assert err.startswith("<goal>:1:7: error: unknown predicate `nope/1`")
    code, _, err = run(capsys, write("f.rules", FACTS), "p(X, Y)")
    assert code == 2 and "`p` is known with 1 argument" in err


def test_a_missing_file(tmp_path, capsys):
    code, out, err = run(capsys, tmp_path / "gone.rules", "p(X)")
    assert (code, out) == (2, "")
    assert err == f"error: {tmp_path / 'gone.rules'}: no such file\n"
    code, _, err = run(capsys, "p(X)", "q(Y)")
    assert code == 2 and "p(X): no such file (the goal comes last)" in err


def test_a_goal_calling_a_planning_predicate_is_refused(write, capsys):
    code, out, err = run(capsys, write("plan.rules", PLANNING), "helper(X), achieve(A, B, C)")
    assert (code, out) == (2, "")
    assert "`achieve/3` is not part of the pure Horn program" in err
    assert "the planner runs the rest" in err


def test_a_world_query_in_the_goal_is_refused_without_a_traceback(write, capsys):
    code, out, err = run(capsys, write("f.rules", FACTS + "relation seen(X: term).\n"), "?seen(X)")
    assert (code, out) == (2, "")
    assert "`seen/1` is not part of the pure Horn program (a query of the world)" in err


def test_an_arithmetic_error_exits_2(write, capsys):
    code, out, err = run(capsys, write("f.rules", FACTS), "X is 1 / 0")
    assert (code, out) == (2, "")
    assert err.startswith("error: arithmetic: division by zero")


def test_a_long_list_in_the_rules(write, capsys):
    items = ",".join(str(i) for i in range(200))
    path = write("big.rules", f"no prelude.\nbig([{items}]).\n")
    assert run(capsys, path, "big([A, B|_])") == (0, "A = 0, B = 1\n", "")


# --- budgets -----------------------------------------------------------------------------


def test_an_exhausted_step_budget_exits_2_with_the_chain(write, capsys):
    path = write("app.rules", APP)
    code, out, err = run(capsys, path, "loop", "--max-steps", "1000")
    assert (code, out) == (2, "")
    assert err.startswith("error: the steps budget (1000 steps) ran out while solving loop\n")
    assert f"called from loop (clause at {path}:4:1) (x11)" in err
    assert "= help: raise it with --max-steps" in err


def test_an_exhausted_depth_budget_exits_2(write, capsys):
    code, out, err = run(capsys, write("app.rules", APP), "loop", "--max-depth", "5")
    assert (code, out) == (2, "")
    assert err.startswith("error: the depth budget (5 nested calls) ran out while solving loop")


def test_an_exhausted_time_budget_exits_2(write, capsys):
    code, out, err = run(capsys, write("d.rules", DIGITS), "r", "--timeout", "0.2")
    assert (code, out) == (2, "")
    assert err.startswith("error: the seconds budget (0.2 s) ran out while solving")
    assert "= help: raise it with --timeout" in err


def test_deep_recursion_runs_within_the_default_budgets(write, capsys):
    path = write("down.rules", "no prelude.\ndown(0).\ndown(N) :- N > 0, M is N - 1, down(M).\n")
    assert run(capsys, path, "down(30000)") == (0, "true\n", "")


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--max-steps", "0", "argument --max-steps: 0 must be at least 1"),
        ("--max-depth", "-3", "argument --max-depth: -3 must be at least 1"),
        ("--max", "0", "argument --max: 0 must be at least 1"),
        ("--max-steps", "many", "argument --max-steps: 'many' is not a whole number"),
    ],
)
def test_bad_budgets_are_rejected_by_the_argument_parser(write, capsys, option, value, message):
    with pytest.raises(SystemExit) as info:
        main(["query", str(write("f.rules", FACTS)), "p(X)", option, value])
    assert info.value.code == 2
    out, err = capsys.readouterr()
    assert out == "" and message in err and "Traceback" not in err


def test_a_timeout_of_zero_is_rejected(write, capsys):
    code, out, err = run(capsys, write("f.rules", FACTS), "p(X)", "--timeout", "0")
    assert (code, out, err) == (2, "", "error: --timeout must be more than 0 seconds\n")


@pytest.mark.parametrize("value", ["inf", "1e400"])
def test_an_endless_timeout_is_rejected(write, capsys, value):
    code, out, err = run(capsys, write("f.rules", FACTS), "p(X)", "--timeout", value)
    assert (code, out, err) == (2, "", "error: --timeout must be a finite number of seconds\n")


# --- a compiled program, as another planner hands it over (DESIGN.md §5) -------------------


def test_a_compiled_program_answers_as_its_rules_do(tmp_path, capsys):
    rules = tmp_path / "app.rules"
    rules.write_text(APP)
    program = tmp_path / "app.json"
    assert main(["compile", str(rules), "-o", str(program)]) == 0
    capsys.readouterr()
    assert run(capsys, program, "app(X, Y, [1, 2])") == run(capsys, rules, "app(X, Y, [1, 2])")
    code, out, _ = run(capsys, program, "app(X, Y, [1, 2])")
    assert (code, out.splitlines()[0]) == (0, "X = [], Y = [1,2]")


def test_a_crafted_program_is_refused_by_field_and_runs_nothing(tmp_path, capsys):
    rules = tmp_path / "app.rules"
    rules.write_text(APP)
    program = tmp_path / "app.json"
    assert main(["compile", str(rules), "-o", str(program)]) == 0
    capsys.readouterr()
    data = json.loads(program.read_text())
    sentinel = tmp_path / "SENTINEL"
    data["clauses"][1]["head"]["args"][2] = {"var": f"__import__('os').mkdir({str(sentinel)!r})"}
    program.write_text(json.dumps(data))
    code, out, err = run(capsys, program, "app(X, Y, [1])")
    assert (code, out) == (2, "")
    assert err.startswith(f"error: {program}: clauses[1].head.args[2]")
    assert "variable slot" in err
    assert not sentinel.exists()


def test_a_compiled_program_is_queried_alone(tmp_path, capsys):
    (tmp_path / "a.json").write_text("{}")
    (tmp_path / "b.rules").write_text(APP)
    code, _, err = run(capsys, tmp_path / "a.json", tmp_path / "b.rules", "true")
    assert code == 2
    assert "queried alone" in err


def test_the_timeout_covers_reading_and_compiling_the_rules(tmp_path, capsys, monkeypatch):
    # 60,000 facts take about a second to read: a 0.05 s budget runs out before any goal.
    monkeypatch.setenv("POSPLAN_NO_CACHE", "1")
    facts = tmp_path / "facts.pl"
    facts.write_text("".join(f"edge(n{i}, n{i * 7 % 60000}).\n" for i in range(60000)))
    code, out, err = run(capsys, facts, "edge(n1, X)", "--timeout", "0.05")
    assert (code, out) == (2, "")
    assert err.startswith(
        "error: the seconds budget (0.05 s) ran out while reading and compiling the rules"
    )
    assert run(capsys, facts, "edge(n1, X)") == (0, "X = n7\n", "")
