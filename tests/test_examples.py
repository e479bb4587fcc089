"""Every example compiles, and does what its README line says."""

from __future__ import annotations

from pathlib import Path

import pytest

from posplan.compiler import check_rules, compile_rules

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
FILES = sorted(p for p in EXAMPLES.rglob("*") if p.suffix in (".rules", ".pl"))


def test_every_example_folder_has_a_readme_line():
    folders = sorted(p.name for p in EXAMPLES.iterdir() if p.is_dir())
    readme = (EXAMPLES / "README.md").read_text(encoding="utf-8")
    assert folders and all(f"`{name}/`" in readme for name in folders)


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(EXAMPLES)))
def test_example_compiles(path):
    result = check_rules([path], use_cache=False)
    assert result.errors == ()
    expected_warnings = ["swapped-arguments"] if path.name == "paper.rules" else []
    assert [w.code for w in result.warnings] == expected_warnings


def test_weak_waist_profile_puts_squatting_before_bending():
    program = compile_rules([EXAMPLES / "profiles" / "reach.rules"], use_cache=False)

    def order(p):
        return [p.clauses[i].name for i in p.index["achieve:positioned-at/2"].clauses]

    assert order(program) == ["stretch_arm", "bend_at_pelvis", "squat"]
    assert order(program.with_profiles(["weak-waist"])) == [
        "stretch_arm",
        "squat",
        "bend_at_pelvis",
    ]
    assert "touch/2" in program.tasks


def test_prolog_knowledge_base_is_entirely_pure():
    program = compile_rules([EXAMPLES / "prolog_kb" / "family.pl"], use_cache=False)
    exported = program.to_prolog()
    for name in ("ancestor(", "collect(", "generation(", ":- dynamic(visited/1)."):
        assert name in exported
    assert all(c.pure for c in program.clauses)


def test_the_tool_shed_plans_as_its_readme_says():
    from posplan.planner.plan import Planner
    from posplan.planner.world import World

    folder = EXAMPLES / "tool_shed"
    program = compile_rules([folder / "shed.rules"], use_cache=False)
    world = World.from_text((folder / "shed.world").read_text(encoding="utf-8"))
    chart = Planner(program, world).plan_task("fetch-and-close(ag, T)").chart
    assert [(str(e.primitive), e.start, e.end) for e in chart] == [
        ("fetch", 0.0, 2.0),
        ("close-door", 2.0, 3.0),
    ]
    retracted = Planner(program, world).plan_task("close-first(ag, T)").retracted
    assert retracted == ("door-open (by close-door(ag))",)
