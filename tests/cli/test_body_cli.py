"""``posplan body``: the figure a user gets, as JSON and as a table with a picture."""

from __future__ import annotations

import json

import pytest

from posplan.cli.main import main

MAIN_POINTS = (
    "pelvis",
    "head",
    "eyes",
    "left_hand",
    "right_hand",
    "left_foot",
    "right_foot",
    "left_shoulder",
    "right_shoulder",
    "com",
)


def run_json(capsys, *args: str) -> dict:
    assert main(["body", "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_top_level_and_types(capsys):
    data = run_json(capsys)
    assert {"joints", "dof", "segments", "points"} <= set(data)
    assert isinstance(data["joints"], list) and len(data["joints"]) == data["joint_count"] >= 36
    for joint in data["joints"]:
        assert {"name", "parent", "dof", "limits", "label", "hand"} <= set(joint)
        assert set(joint["limits"]) == set(joint["dof"])
        for band in joint["limits"].values():
            lo, hi = band["maximal"]
            clo, chi = band["comfortable"]
            assert lo <= clo <= chi <= hi
    names = [j["name"] for j in data["joints"]]
    assert names[0] == "Hips" and data["joints"][0]["parent"] is None
    assert all(j["parent"] in names[:k] for k, j in enumerate(data["joints"]) if k)
    assert data["dof"]["without_hands"] >= 88
    assert data["dof"]["with_hands"] > data["dof"]["without_hands"]
    assert data["dof"]["root"] == 6
    assert all(isinstance(s["name"], str) and s["mass"] > 0 for s in data["segments"])
    assert data["measures"]["sex"] == "male"


def test_limits_are_in_degrees_and_the_spine_shares_the_torso(capsys):
    joints = {j["name"]: j for j in run_json(capsys)["joints"]}
    assert joints["LeftForeArm"]["limits"]["flexion"]["maximal"] == [0.0, 150.0]
    assert joints["LeftForeArm"]["limits"]["flexion"]["comfortable"] == [60.0, 100.0]
    vertebrae = [n for n in joints if n == "Spine" or n.startswith("Spine")]
    assert len(vertebrae) == 17
    # The vertebrae's shares of the torso's 80° flexion add up to it.
    total = sum(joints[n]["limits"]["flexion"]["maximal"][1] for n in vertebrae)
    assert total == pytest.approx(80.0, abs=1e-4)
    assert all(joints[n]["limits"]["flexion"]["maximal"][1] < 80.0 for n in vertebrae)
    assert joints["Hips"]["dof"] == ["x", "y", "z", "yaw", "pitch", "roll"]


@pytest.mark.parametrize("sex", ["male", "female"])
def test_segment_masses_sum_to_the_mass(capsys, sex):
    data = run_json(capsys, "--mass", "72.5", "--sex", sex)
    assert abs(sum(s["mass"] for s in data["segments"]) - 72.5) < 1e-9
    assert data["measures"]["sex"] == sex


def test_points_are_present_and_the_head_is_above_the_pelvis(capsys):
    points = run_json(capsys, "--stature", "1.80")["points"]
    for name in MAIN_POINTS:
        assert len(points[name]) == 3
    assert points["head"][2] > points["com"][2] > points["left_foot"][2]
    assert points["head"][2] > points["pelvis"][2] + 0.5
    assert points["left_hand"][1] > 0 > points["right_hand"][1]  # y is the figure's left
    assert points["left_foot"][2] == pytest.approx(0.0, abs=1e-9)
    assert points["head_top"][2] == pytest.approx(1.80)


def test_percentiles_order_the_statures(capsys):
    small = run_json(capsys, "--percentile", "5")
    large = run_json(capsys, "--percentile", "95")
    assert small["measures"]["stature"] < large["measures"]["stature"]
    assert small["points"]["head"][2] < large["points"]["head"][2]
    assert small["measures"]["percentile"] == 5


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--stature", "0"], "error: stature: expected metres between 0.5 and 2.6, got 0"),
        (["--stature", "nan"], "error: stature: expected a finite number, got nan"),
        (["--mass", "-3"], "error: mass: expected kilograms between 10 and 400, got -3"),
        (["--percentile", "150"], "error: percentile: expected a value between 0 and 100"),
    ],
)
def test_bad_measures_name_the_field(capsys, args, message):
    assert main(["body", *args]) == 2
    out = capsys.readouterr()
    assert out.out == ""
    assert out.err.strip().startswith(message)
    assert len(out.err.strip().splitlines()) == 1
    assert "Traceback" not in out.err


def test_an_unparsable_number_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["body", "--mass", "heavy"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "argument --mass: expected a number, got 'heavy'" in err
    assert "Traceback" not in err


def test_sex_and_percentile_exclude_each_other(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["body", "--sex", "female", "--percentile", "50"])
    assert exc.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


def test_text_mode_prints_the_table_and_writes_the_picture(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["body", "--stature", "1.70", "--mass", "70"]) == 0
    out = capsys.readouterr()
    lines = out.out.splitlines()
    assert lines[0] == "figure: stature 1.700 m, mass 70.0 kg, male"
    assert any(line.split()[:3] == ["LeftForeArm", "LeftArm", "flexion"] for line in lines)
    assert any(line.startswith("degrees of freedom: ") and "without" in line for line in lines)
    assert any(line.split() == ["total", "70.000"] for line in lines)
    assert any(line.split()[0] == "com" for line in lines if line)
    picture = tmp_path / "posplan-body.png"
    assert picture.read_bytes().startswith(b"\x89PNG")
    assert "wrote posplan-body.png" in out.err
    assert [p.name for p in tmp_path.iterdir()] == ["posplan-body.png"]


def test_picture_path_and_json_with_a_picture(capsys, tmp_path):
    target = tmp_path / "me.png"
    assert main(["body", "--json", "--picture", str(target)]) == 0
    out = capsys.readouterr()
    assert "joints" in json.loads(out.out)
    assert target.read_bytes().startswith(b"\x89PNG")
    assert main(["body", "--picture", str(tmp_path / "missing" / "me.png")]) == 2
    out = capsys.readouterr()
    assert out.out == "" and "does not exist" in out.err


def test_json_without_picture_writes_nothing(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run_json(capsys)
    assert list(tmp_path.iterdir()) == []
