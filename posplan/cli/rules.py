"""``posplan check``, ``posplan compile`` and ``posplan fmt``: rule files checked, compiled
and laid out (paper §2.3; DESIGN.md §4–5).

Exit codes: 0 success (warnings allowed), 1 ``fmt --check`` found a file to reformat, 2 an
error in a rule file or in the command.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from posplan.cli.arguments import (
    EXIT_BAD_INPUT,
    EXIT_NO,
    EXIT_OK,
    RULES_PATH_HELP,
    Handler,
    Subparsers,
    add_command,
    add_json_option,
    add_path_option,
)
from posplan.cli.output_files import write_atomically
from posplan.compiler import check_rules
from posplan.compiler.imports import stdlib_dir
from posplan.compiler.json_io import program_to_json
from posplan.compiler.profiles import apply_profiles
from posplan.compiler.prolog import program_to_prolog
from posplan.dsl.formatter import format_source
from posplan.dsl.parser import read_source
from posplan.errors import Diagnostic, UsageError, render_all


def _files(args: argparse.Namespace) -> list[Path]:
    files = [Path(f) for f in args.files]
    if getattr(args, "stdlib", False):
        files = sorted(stdlib_dir().glob("*.rules")) + files
    if not files:
        raise UsageError("name at least one .rules file (or pass --stdlib)")
    return files


def _report(diagnostics: Sequence[Diagnostic], as_json: bool) -> None:
    if as_json:
        print(json.dumps([d.to_json() for d in diagnostics], indent=2))
        return
    if diagnostics:
        print(render_all(diagnostics), file=sys.stderr)


def cmd_check(args: argparse.Namespace) -> int:
    result = check_rules(_files(args), search_path=args.path)
    _report(result.diagnostics, args.json)
    if result.program is None:
        if not args.json:
            print(
                f"{len(result.errors)} error(s), {len(result.warnings)} warning(s)", file=sys.stderr
            )
        return EXIT_BAD_INPUT
    if not args.json:
        p = result.program
        print(
            f"ok: {len(p.sources)} file(s), {len(p.clauses)} clause(s), "
            f"{len(p.primitives)} primitive(s), {len(result.warnings)} warning(s)"
        )
    return EXIT_OK


def cmd_compile(args: argparse.Namespace) -> int:
    result = check_rules(_files(args), search_path=args.path)
    _report(result.diagnostics, False)
    if result.program is None:
        return EXIT_BAD_INPUT
    program = result.program
    if args.profile:
        program = apply_profiles(program, tuple(args.profile))
    text = json.dumps(program_to_json(program), indent=None if args.compact else 1) + "\n"
    outputs = [(Path(args.prolog), program_to_prolog(program))] if args.prolog else []
    if args.output not in (None, "-"):
        outputs.append((Path(args.output), text))
    write_atomically(*outputs)
    if args.output in (None, "-"):
        sys.stdout.write(text)
    else:
        print(f"wrote {args.output}: {len(program.clauses)} clause(s)", file=sys.stderr)
    return EXIT_OK


def cmd_fmt(args: argparse.Namespace) -> int:
    status = EXIT_OK
    for name in args.files:
        source = read_source(name)
        text = format_source(source)
        if args.check:
            if text != source.text:
                print(f"{name}: would be reformatted", file=sys.stderr)
                status = EXIT_NO
        elif args.write:
            if text != source.text:
                write_atomically((Path(name), text))
        else:
            sys.stdout.write(text)
    return status


def add_rules_commands(sub: Subparsers) -> None:
    """Add ``check``, ``compile`` and ``fmt`` to the ``posplan`` command's subparsers."""

    def rules_command(name: str, help_text: str, handler: Handler) -> argparse.ArgumentParser:
        p = add_command(sub, name, help_text, handler)
        p.add_argument("files", nargs="*", metavar="FILE", help=".rules files")
        p.add_argument("--stdlib", action="store_true", help="include every standard file")
        add_path_option(p, RULES_PATH_HELP)
        return p

    p = rules_command("check", "check rule files and report errors and warnings", cmd_check)
    add_json_option(p, "print the diagnostics as JSON")

    p = rules_command("compile", "compile rule files into a program (JSON)", cmd_compile)
    p.add_argument("-o", "--output", metavar="FILE", help="write the JSON here (default: stdout)")
    p.add_argument("--prolog", metavar="FILE", help="also write the pure Horn part as Prolog")
    p.add_argument(
        "--profile",
        action="append",
        default=[],
        metavar="NAME",
        help="apply an agent profile to the comfort order (repeatable)",
    )
    p.add_argument("--compact", action="store_true", help="no indentation in the JSON")

    p = add_command(sub, "fmt", "print rule files in canonical layout", cmd_fmt)
    p.add_argument("files", nargs="+", metavar="FILE", help=".rules files")
    group = p.add_mutually_exclusive_group()
    group.add_argument(
        "--check", action="store_true", help="exit 1 if a file is not in canonical layout"
    )
    group.add_argument("--write", action="store_true", help="rewrite the files in place")
