"""The chart picture: lanes by body part, overlaps in sub-rows, PNG and SVG written atomically."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from posplan.compiler import compile_rules
from posplan.compiler.compile import compile_text
from posplan.compiler.terms import PART, Struct
from posplan.errors import PosplanError
from posplan.motion.chart import (
    NO_MOTION,
    WHOLE_BODY,
    ChartError,
    default_part_of,
    draw_chart,
    lay_out,
    part_of_program,
)
from posplan.planner.plan import Planner
from posplan.planner.records import ChartEntry
from posplan.planner.simulated_world import SimulatedWorld

SHED = Path(__file__).resolve().parents[2] / "examples" / "tool_shed"
SVG = "{http://www.w3.org/2000/svg}"


def hand(name: str) -> Struct:
    return Struct(PART, ("ag", name))


def entry(action: Struct, start: float, end: float) -> ChartEntry:
    return ChartEntry(action, action.indicator, start, end, None)


def move(part: str, goal: str) -> Struct:
    return Struct("move", ("ag", hand("right_shoulder"), hand(part), goal))


# Two overlapping motions of the right hand, one of the left hand, one of the whole body.
HAND_MADE = (
    entry(move("right_hand", "shelf"), 0.0, 1.0),
    entry(Struct("grasp", ("ag", hand("right_hand"), "block")), 0.5, 1.5),
    entry(move("left_hand", "table"), 0.2, 0.8),
    entry(Struct("walk", ("ag", "door")), 1.0, 3.0),
)


@pytest.fixture(scope="module")
def shed_result():
    program = compile_rules([SHED / "shed.rules"], use_cache=False)
    world = SimulatedWorld.from_text(
        (SHED / "shed.world").read_text(encoding="utf-8"), "shed.world"
    )
    return Planner(program, world).plan_task("fetch-and-close(ag, T)")


def svg_of(path: Path) -> ET.Element:
    return ET.parse(path).getroot()


def bar_groups(root: ET.Element) -> list[ET.Element]:
    return [g for g in root.iter(f"{SVG}g") if g.get("id", "").startswith("bar-")]


def texts(root: ET.Element) -> str:
    return "\n".join("".join(t.itertext()) for t in root.iter(f"{SVG}text"))


def test_the_default_part_of_reads_the_prelude_primitives_arguments():
    assert default_part_of(move("left_hand", "x")) == "left_hand"
    orient = Struct("orient", ("ag", hand("waist"), hand("eyes"), "book"))
    assert default_part_of(orient) == "eyes"
    assert default_part_of(Struct("step", ("ag", hand("left_foot"), "p"))) == "left_foot"
    assert default_part_of(Struct("walk", ("ag", "door"))) == "pelvis"
    assert default_part_of(Struct("release", ("ag", hand("left_hand"), "cup"))) == "left_hand"
    assert default_part_of(Struct("fetch", ("ag", "hammer"))) == WHOLE_BODY


def test_part_of_program_reads_the_declared_part():
    prog = compile_text(
        "task t(Ag): happen(move(Ag, Ag.waist, Ag.head, up), [T0, T1]).", use_cache=False
    )
    part_of = part_of_program(prog)
    assert part_of(move("right_hand", "shelf")) == "right_hand"
    assert part_of(Struct("walk", ("ag", "door"))) == "pelvis"
    assert part_of(Struct("unknown", ("ag",))) == WHOLE_BODY


def test_overlapping_motions_of_one_part_go_to_different_rows():
    bars = lay_out(HAND_MADE)
    by_label = {b.label: b for b in bars}
    first = by_label["move(ag, ag.right_shoulder, ag.right_hand, shelf)"]
    second = by_label["grasp(ag, ag.right_hand, block)"]
    assert first.lane == second.lane == "right_hand"
    assert {first.row, second.row} == {0, 1}
    assert (second.start, second.end) == (0.5, 1.5)
    # Alone in their lanes, the others stay in row 0.
    assert by_label["move(ag, ag.right_shoulder, ag.left_hand, table)"].row == 0
    assert by_label["walk(ag, door)"].lane == "pelvis"
    # Lanes in the order their first motion starts.
    assert list(dict.fromkeys(b.lane for b in bars)) == ["right_hand", "left_hand", "pelvis"]


def test_a_motion_that_starts_when_another_ends_reuses_its_row():
    times = [(0.0, 1.0), (1.0, 2.0), (0.5, 1.8), (2.0, 2.5)]
    chart = tuple(entry(move("right_hand", f"p{i}"), s, e) for i, (s, e) in enumerate(times))
    rows = {(b.start, b.end): b.row for b in lay_out(chart)}
    assert rows == {(0.0, 1.0): 0, (1.0, 2.0): 0, (0.5, 1.8): 1, (2.0, 2.5): 0}


def test_labels_are_shortened():
    long_goal = Struct("p", tuple(f"argument{i}" for i in range(10)))
    (bar,) = lay_out((entry(Struct("walk", ("ag", long_goal)), 0.0, 1.0),))
    assert len(bar.label) == 60 and bar.label.endswith("...")


def test_the_hand_made_chart_is_drawn(tmp_path):
    png, svg = draw_chart(HAND_MADE, tmp_path / "c.png", tmp_path / "c.svg", title="hands")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    root = svg_of(svg)
    groups = bar_groups(root)
    assert len(groups) == len(HAND_MADE)
    # Each bar group holds the one drawn rectangle of its motion.
    assert all(len(list(g.iter(f"{SVG}path"))) == 1 for g in groups)
    words = texts(root)
    for lane in ("right_hand", "left_hand", "pelvis"):
        assert lane in words
    assert "grasp right_hand block" in words  # the bar shows the action without the agent
    assert "walk door" in words
    assert "time [s]" in words and "hands" in words
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.png", "c.svg"]


def test_a_planned_chart_is_drawn(tmp_path, shed_result):
    assert len(shed_result.chart) == 2
    png, svg = draw_chart(shed_result.chart, tmp_path / "shed.png", tmp_path / "shed.svg")
    assert png.read_bytes()[:4] == b"\x89PNG"
    root = svg_of(svg)
    assert len(bar_groups(root)) == 2
    words = texts(root)
    assert "fetch hammer" in words and "close-door" in words
    assert WHOLE_BODY in words
    # Sequential motions of one lane share a row.
    assert [b.row for b in lay_out(shed_result.chart)] == [0, 0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shed.png", "shed.svg"]


def test_a_plan_with_no_motions_gets_an_empty_chart_that_says_so(tmp_path):
    # A goal that holds already needs no motion: the chart is drawn, empty, with the reason.
    assert lay_out(()) == []
    png, svg = draw_chart((), tmp_path / "c.png", tmp_path / "c.svg", title="look-at(ag, cup)")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    root = svg_of(svg)
    assert bar_groups(root) == []
    words = texts(root)
    assert NO_MOTION in words and "look-at(ag, cup)" in words and "time [s]" in words
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.png", "c.svg"]


def test_identical_charts_give_identical_files(tmp_path):
    # matplotlib writes the date into an SVG and salts its clip-path ids at random; the
    # chart must be the same file from run to run. (Labels are clipped to their bars, so
    # the SVG has clip paths to name.)
    first = draw_chart(HAND_MADE, tmp_path / "a.png", tmp_path / "a.svg", title="hands")
    second = draw_chart(HAND_MADE, tmp_path / "b.png", tmp_path / "b.svg", title="hands")
    svg = first[1].read_text()
    assert "clip-path" in svg and "<dc:date>" not in svg
    for a, b in zip(first, second):
        assert a.read_bytes() == b.read_bytes()


def test_an_entry_ending_before_it_starts_is_named(tmp_path):
    bad = (entry(move("right_hand", "a"), 0.0, 1.0), entry(move("left_hand", "b"), 2.0, 1.0))
    with pytest.raises(ChartError, match=r"chart entry 2 \(move\(.*left_hand, b\)\): end 1.0 s"):
        lay_out(bad)


def test_a_missing_folder_writes_nothing(tmp_path):
    with pytest.raises(PosplanError, match="does not exist"):
        draw_chart(HAND_MADE, tmp_path / "c.png", tmp_path / "nowhere" / "c.svg")
    assert list(tmp_path.iterdir()) == []


def test_a_failed_write_leaves_no_temp_file_and_keeps_the_old_files(tmp_path):
    png = tmp_path / "c.png"
    png.write_bytes(b"old")
    # A folder where the SVG should go: the PNG's temp file must be removed, the old PNG kept.
    with pytest.raises(PosplanError, match="is a folder"):
        draw_chart(HAND_MADE, png, tmp_path)
    assert png.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.png"]


def test_an_unwritable_second_file_removes_the_first_temp_file(tmp_path):
    png = tmp_path / "c.png"
    png.write_bytes(b"old")
    # A name of 250 characters is allowed, but its temp file's longer name is not: the
    # SVG's temp file cannot be created after the PNG's has been written.
    with pytest.raises(PosplanError, match=r"x{246}\.svg: cannot be written: File name too long"):
        draw_chart(HAND_MADE, png, tmp_path / ("x" * 246 + ".svg"))
    assert png.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.png"]


def test_a_name_too_long_to_look_up_is_a_clear_error(tmp_path):
    with pytest.raises(PosplanError, match="cannot be written: File name too long"):
        draw_chart(HAND_MADE, tmp_path / ("x" * 300 + ".png"), tmp_path / "c.svg")
    assert list(tmp_path.iterdir()) == []


def test_numbers_in_labels_are_rounded_to_the_centimetre():
    from posplan.compiler.terms import Struct, make_list
    from posplan.motion.chart import lay_out
    from posplan.planner.records import ChartEntry

    move = Struct("move", ("ag", "toes", "pelvis", make_list([0.7020000000000002, 0.61615, 0.5])))
    (bar,) = lay_out([ChartEntry(move, "move", 0.0, 1.0, None)])
    assert bar.label == "move(ag, toes, pelvis, [0.7, 0.62, 0.5])"
    # The bar itself shows it without the agent.
    assert bar.text == "move toes pelvis [0.7, 0.62, 0.5]"


def test_rounded_keeps_the_millimetre_and_drops_negative_zero():
    from posplan.compiler.terms import make_list
    from posplan.compiler.writer import pretty
    from posplan.motion.chart import rounded

    goal = make_list([0.55, 5.5109105961630896e-17, 0.9275, -0.0001, 0.7020000000000002])
    assert pretty(rounded(goal)) == "[0.55, 0, 0.927, 0, 0.702]"
    assert str(rounded(-0.0)) == "0.0"
