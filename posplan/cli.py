"""The ``posplan`` command: ``check``, ``compile``, ``query`` and ``fmt``.

Exit codes (DESIGN.md §10): 0 success (warnings allowed), 1 "no" (``fmt --check`` found a
file to reformat, ``query`` found no solution), 2 bad input, usage or an exhausted budget.
Every problem prints as a message, never as a traceback; output files are written
atomically, so a failure leaves none behind.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

from posplan import __version__
from posplan.cli_body import add_body_command
from posplan.cli_plan import add_plan_commands
from posplan.cli_query import add_query_command
from posplan.cli_scene import add_scene_command
from posplan.cli_solvers import add_solvers_command
from posplan.compiler import check_rules
from posplan.compiler.imports import stdlib_dir
from posplan.dsl.formatter import format_source
from posplan.dsl.parser import read_source
from posplan.entry import exit_code_of
from posplan.errors import Diagnostic, PosplanError, SourceError, UsageError, render_all


def _mode_for(path: Path) -> int:
    try:
        return path.stat().st_mode & 0o777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def write_atomically(*outputs: tuple[Path, str]) -> None:
    """Write each ``(path, text)`` through a temporary file beside it, renaming only once
    every file is written, so that a failure leaves no output behind (DESIGN.md §10).
    """
    temps: list[tuple[str, Path]] = []
    try:
        for path, text in outputs:
            if path.is_symlink():  # rewrite the file the link points to, keep the link
                path = path.resolve()
            folder = path.parent if str(path.parent) else Path(".")
            if path.is_dir():
                raise UsageError(f"{path}: is a folder; name a file to write")
            if not folder.is_dir():
                raise UsageError(f"{path}: the folder {folder} does not exist")
            try:
                fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
                temps.append((tmp, path))
                with os.fdopen(fd, "w", encoding="utf-8") as f:
                    f.write(text)
                # mkstemp makes the file private; give it the mode a new file would get.
                os.chmod(tmp, _mode_for(path))
            except OSError as exc:
                raise UsageError(f"{path}: cannot be written: {exc.strerror}") from None
        for tmp, path in temps:
            try:
                os.replace(tmp, path)
            except OSError as exc:
                raise UsageError(f"{path}: cannot be written: {exc.strerror}") from None
        temps.clear()
    finally:
        for tmp, _ in temps:
            Path(tmp).unlink(missing_ok=True)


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
            print(f"{len(result.errors)} error(s), {len(result.warnings)} warning(s)",
                  file=sys.stderr)  # fmt: skip
        return 2
    if not args.json:
        p = result.program
        print(
            f"ok: {len(p.sources)} file(s), {len(p.clauses)} clause(s), "
            f"{len(p.primitives)} primitive(s), {len(result.warnings)} warning(s)"
        )
    return 0


def cmd_compile(args: argparse.Namespace) -> int:
    result = check_rules(_files(args), search_path=args.path)
    _report(result.diagnostics, False)
    if result.program is None:
        return 2
    program = result.program
    if args.profile:
        program = program.with_profiles(args.profile)
    text = json.dumps(program.to_json(), indent=None if args.compact else 1) + "\n"
    outputs = [(Path(args.prolog), program.to_prolog())] if args.prolog else []
    if args.output not in (None, "-"):
        outputs.append((Path(args.output), text))
    write_atomically(*outputs)
    if args.output in (None, "-"):
        sys.stdout.write(text)
    else:
        print(f"wrote {args.output}: {len(program.clauses)} clause(s)", file=sys.stderr)
    return 0


def cmd_fmt(args: argparse.Namespace) -> int:
    status = 0
    for name in args.files:
        source = read_source(name)
        text = format_source(source)
        if args.check:
            if text != source.text:
                print(f"{name}: would be reformatted", file=sys.stderr)
                status = 1
        elif args.write:
            if text != source.text:
                write_atomically((Path(name), text))
        else:
            sys.stdout.write(text)
    return status


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="posplan",
        description="Human body motion by symbolic reasoning: motion rules, goal reduction, "
        "posture solvers.",
    )
    parser.add_argument("--version", action="version", version=f"posplan {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def rules_command(name: str, help_text: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.add_argument("files", nargs="*", metavar="FILE", help=".rules files")
        p.add_argument("--stdlib", action="store_true", help="include every standard file")
        p.add_argument("--path", action="append", default=[], metavar="DIR",
                       help="another folder to search for imports (repeatable)")  # fmt: skip
        return p

    p = rules_command("check", "check rule files and report errors and warnings")
    p.add_argument("--json", action="store_true", help="print the diagnostics as JSON")
    p.set_defaults(run=cmd_check)

    p = rules_command("compile", "compile rule files into a program (JSON)")
    p.add_argument("-o", "--output", metavar="FILE", help="write the JSON here (default: stdout)")
    p.add_argument("--prolog", metavar="FILE", help="also write the pure Horn part as Prolog")
    p.add_argument("--profile", action="append", default=[], metavar="NAME",
                   help="apply an agent profile to the comfort order (repeatable)")  # fmt: skip
    p.add_argument("--compact", action="store_true", help="no indentation in the JSON")
    p.set_defaults(run=cmd_compile)

    add_query_command(sub)
    add_body_command(sub)
    add_solvers_command(sub)
    add_scene_command(sub)
    add_plan_commands(sub)

    p = sub.add_parser("fmt", help="print rule files in canonical layout")
    p.add_argument("files", nargs="+", metavar="FILE")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--check", action="store_true",
                       help="exit 1 if a file is not in canonical layout")  # fmt: skip
    group.add_argument("--write", action="store_true", help="rewrite the files in place")
    p.set_defaults(run=cmd_fmt)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except SourceError as exc:
        print(exc.render(), file=sys.stderr)
        return exc.exit_code
    except PosplanError as exc:
        print(exc.render(), file=sys.stderr)
        return exc.exit_code
    except RecursionError:  # a safety net: the compiler reports deep terms where it can
        print("error: a term is nested too deeply for posplan", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        return exit_code_of(exc)


if __name__ == "__main__":
    # Through the console script's entry, so that SIGTERM cleans up as it does there.
    from posplan.entry import main as entry_main

    sys.exit(entry_main())
