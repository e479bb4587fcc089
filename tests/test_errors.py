"""The one did-you-mean helper of posplan.errors: which names it suggests and how it words
the suggestion.
"""

from __future__ import annotations

from posplan.errors import close_names, did_you_mean

PARTS = ["left_hand", "right_hand", "left_foot", "left_knee", "head"]


def test_the_closest_name_alone_by_default():
    assert close_names("lef_hand", PARTS) == ["left_hand"]
    assert close_names("hand", PARTS) == ["head"]


def test_several_names_closest_first_and_at_most_n():
    # "head" is closer to "hand" than "left_hand" is, though it comes later in the list
    assert close_names("hand", PARTS, n=3) == ["head", "left_hand"]
    assert close_names("left_han", PARTS, n=3) == ["left_hand", "left_knee"]
    assert close_names("left_han", PARTS, n=1) == ["left_hand"]


def test_nothing_close_is_no_name_and_no_suggestion():
    assert close_names("xyzzy", PARTS, n=3) == []
    assert close_names("hand", []) == []
    assert did_you_mean("xyzzy", PARTS) is None


def test_any_iterable_of_candidates():
    assert close_names("hnad", {"hand": 0, "foot": 1}) == ["hand"]
    assert did_you_mean("hnad", (n for n in ("hand", "foot"))) == "did you mean `hand`?"


def test_the_suggestion_in_backquotes_by_default():
    assert did_you_mean("lef_hand", PARTS) == "did you mean `left_hand`?"


def test_the_quote_and_the_prefix():
    assert did_you_mean("tabel", ["table", "chair"], quote="'") == "did you mean 'table'?"
    guess = did_you_mean("tabel", ["table", "chair"], prefix="objects.")
    assert guess == "did you mean `objects.table`?"
    # the prefix is written, not matched: the name is compared with the bare candidates
    assert did_you_mean("objects.tabel", ["table"], prefix="objects.") is None
