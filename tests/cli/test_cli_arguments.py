"""The options, argument types and exit codes the ``posplan`` commands share."""

from __future__ import annotations

import argparse

import pytest

from posplan.cli.arguments import (
    EXIT_BAD_INPUT,
    EXIT_NO,
    EXIT_OK,
    RULES_PATH_HELP,
    TASK_PATH_HELP,
    add_command,
    add_json_option,
    add_path_option,
    number,
    positive_whole_number,
    seed_number,
)
from posplan.cli.main import build_parser


def test_a_command_gets_its_help_as_description_and_its_handler():
    parser = argparse.ArgumentParser(prog="p")
    sub = parser.add_subparsers(dest="command", required=True)
    command = add_command(sub, "go", "do the thing", lambda args: 7, epilog="the end")
    add_json_option(command, "as JSON")
    add_path_option(command, RULES_PATH_HELP)
    args = parser.parse_args(["go", "--json", "--path", "a", "--path", "b"])
    assert args.run(args) == 7
    assert args.json is True and args.path == ["a", "b"]
    assert parser.parse_args(["go"]).path == []  # a fresh list: --path appends to it
    text = command.format_help()
    assert "do the thing" in text and "the end" in text and "as JSON" in text


@pytest.mark.parametrize(("text", "value"), [("1", 1), ("12", 12), ("1000000", 10**6)])
def test_a_positive_whole_number(text, value):
    assert positive_whole_number(text) == value


@pytest.mark.parametrize(
    ("text", "message"),
    [("0", "0 must be at least 1"), ("-2", "-2 must be at least 1"), ("1.5", "'1.5' is not")],
)
def test_not_a_positive_whole_number_is_named(text, message):
    with pytest.raises(argparse.ArgumentTypeError, match=message):
        positive_whole_number(text)


def test_a_number_lets_nan_through_for_the_field_to_refuse():
    assert number("1.75") == 1.75
    assert number("nan") != number("nan")
    with pytest.raises(argparse.ArgumentTypeError, match="expected a number, got 'tall'"):
        number("tall")


def test_a_seed_is_a_whole_number_below_2_to_the_32():
    assert seed_number("0") == 0 and seed_number(str(2**32 - 1)) == 2**32 - 1
    with pytest.raises(argparse.ArgumentTypeError, match="must be from 0 to 4294967295"):
        seed_number(str(2**32))
    with pytest.raises(argparse.ArgumentTypeError, match="expected a whole number"):
        seed_number("1e3")


def test_the_exit_codes_are_those_of_the_design():
    assert (EXIT_OK, EXIT_NO, EXIT_BAD_INPUT) == (0, 1, 2)


@pytest.mark.parametrize(
    ("command", "path_help"),
    [
        ("check", RULES_PATH_HELP),
        ("compile", RULES_PATH_HELP),
        ("query", RULES_PATH_HELP),
        ("scene", TASK_PATH_HELP),
        ("plan", TASK_PATH_HELP),
        ("demo", TASK_PATH_HELP),
        ("explain", TASK_PATH_HELP),
    ],
)
def test_each_command_says_where_its_path_folders_are_for(command, path_help):
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    [path] = [a for a in sub.choices[command]._actions if "--path" in a.option_strings]
    assert path.help == path_help and path.default == [] and path.metavar == "DIR"


def test_every_command_is_described_by_its_own_help():
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    helps = {choice.dest: choice.help for choice in sub._choices_actions}
    for name, parser in sub.choices.items():
        assert parser.description == helps[name], name
