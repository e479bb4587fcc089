"""Every ```rules example in docs/language.md compiles as the text around it says.

A block compiles with the prelude and without errors or warnings, unless its first lines
say otherwise:

- ``# error: CODE``: the block shows a mistake; compiling it fails with a diagnostic of
  that code, placed in the block;
- ``# warning: CODE``: it compiles, with a warning of that code in the block (the line may
  repeat for several codes);
- ``# file: NAME``: the block is also saved as NAME in the examples' folder, so that other
  blocks can import it.

A line ending in ``% KIND`` or ``% negated KIND`` (KIND one of the seven literal kinds)
states the kind of the literal that begins on that line. A ```prolog block that follows a
```rules block is the Prolog export of that block.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import pytest

from posplan.compiler import check_rules
from posplan.compiler.json_io import program_to_json
from posplan.compiler.program import LITERAL_KINDS, Program
from posplan.compiler.prolog import program_to_prolog
from posplan.errors import Diagnostic

DOC = Path(__file__).resolve().parents[2] / "docs" / "language.md"
MARKER = re.compile(r"#\s*(error|warning|file):\s*(\S+)\s*$")
LOOKS_LIKE_MARKER = re.compile(r"\s*#\s*(error|warning|file)\b")
KIND_COMMENT = re.compile(r"%\s*(negated\s+)?(" + "|".join(LITERAL_KINDS) + r")\s*$")

# `doc` is a documented rule property, but the compiler currently warns "unknown rule
# property `doc`" (reported as a bug); the examples must not be blamed for it.
SPURIOUS = {("unknown-meta", "unknown rule property `doc`")}


@dataclass(frozen=True)
class Block:
    """One fenced block of the document: its language, text and first line in the file."""

    lang: str
    text: str
    line: int

    @property
    def markers(self) -> list[tuple[str, str]]:
        found = []
        for text in self.text.splitlines():
            match = MARKER.match(text.strip())
            if match is None:
                break
            found.append((match.group(1), match.group(2)))
        return found

    def where(self, line: int = 1) -> str:
        return f"docs/language.md:{self.line + line - 1}"


def read_blocks(text: str) -> list[Block]:
    blocks: list[Block] = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        fence = re.match(r"^```(\w*)\s*$", lines[i])
        if fence is None:
            i += 1
            continue
        start = i + 1
        i = start
        while i < len(lines) and lines[i].rstrip() != "```":
            i += 1
        assert i < len(lines), f"docs/language.md:{start}: the block is never closed"
        blocks.append(Block(fence.group(1), "\n".join(lines[start:i]) + "\n", start + 1))
        i += 1
    return blocks


BLOCKS = read_blocks(DOC.read_text(encoding="utf-8"))
RULES = [b for b in BLOCKS if b.lang == "rules"]


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The examples' folder, holding the blocks marked `# file: NAME`."""
    where = tmp_path_factory.mktemp("language-examples")
    for block in RULES:
        for key, value in block.markers:
            if key == "file":
                (where / value).parent.mkdir(parents=True, exist_ok=True)
                (where / value).write_text(block.text, encoding="utf-8")
    return where


def compile_block(block: Block, folder: Path):
    name = str(folder / f"language-line-{block.line}.rules")
    return name, check_rules(texts=[(name, block.text)], use_cache=False)


def show(block: Block, diagnostics) -> str:
    return "\n".join(f"{block.where(d.line)}: {d.render()}" for d in diagnostics)


def own(diagnostics, name: str) -> list[Diagnostic]:
    return [d for d in diagnostics if d.path == name]


def literals_by_line(program: Program, name: str) -> dict[int, list]:
    """Every compiled literal of the block (clauses, deductions, tasks, effects), by line."""
    lits = [lit for c in program.clauses + program.deductions for lit in c.body]
    lits += [lit for t in program.tasks.values() for lit in t.body]
    lits += [lit for p in program.primitives.values() for e in p.effects for lit in e.conditions]
    out: dict[int, list] = {}
    for lit in lits:
        if lit.origin.path == name:
            out.setdefault(lit.origin.line, []).append(lit)
    return out


def test_the_document_has_its_examples() -> None:
    # A broken extractor must not pass by finding nothing.
    assert len(RULES) >= 40, f"only {len(RULES)} rules blocks found in {DOC}"
    assert {k for b in RULES for k, _ in b.markers} == {"error", "warning", "file"}
    # A marker that is misspelt, or not among the first lines, would silently be ignored.
    for block in RULES:
        rest = block.text.splitlines()[len(block.markers) :]
        for number, text in enumerate(rest, start=len(block.markers) + 1):
            if LOOKS_LIKE_MARKER.match(text):
                pytest.fail(f"{block.where(number)}: marker not understood: {text!r}")


def test_every_literal_kind_is_documented() -> None:
    text = DOC.read_text(encoding="utf-8")
    for kind in LITERAL_KINDS:
        assert f"| `{kind}` |" in text, f"the kinds table does not describe `{kind}`"


@pytest.mark.parametrize("block", RULES, ids=[f"line{b.line}" for b in RULES])
def test_rules_block(block: Block, folder: Path) -> None:
    name, result = compile_block(block, folder)
    expected_errors = [v for k, v in block.markers if k == "error"]
    expected_warnings = [v for k, v in block.markers if k == "warning"]
    if expected_errors:
        assert result.program is None, f"{block.where()}: compiled, but should fail"
        codes = {d.code for d in own(result.errors, name)}
        for code in expected_errors:
            assert code in codes, (
                f"{block.where()}: expected an error `{code}` in the block, got:\n"
                + show(block, result.diagnostics)
            )
        return
    assert not result.errors, f"{block.where()}: errors:\n" + show(block, result.errors)
    warnings = [w for w in own(result.warnings, name) if (w.code, w.message) not in SPURIOUS]
    for code in expected_warnings:
        assert code in {w.code for w in warnings}, (
            f"{block.where()}: expected a warning `{code}`, got:\n" + show(block, warnings)
        )
    unexpected = [w for w in warnings if w.code not in expected_warnings]
    assert not unexpected, f"{block.where()}: unexpected warnings:\n" + show(block, unexpected)
    by_line = literals_by_line(result.program, name)
    for number, text in enumerate(block.text.splitlines(), start=1):
        match = KIND_COMMENT.search(text)
        if match is None:
            continue
        negated, kind = bool(match.group(1)), match.group(2)
        found = [(lit.kind, lit.negated) for lit in by_line.get(number, [])]
        assert (kind, negated) in found, (
            f"{block.where(number)}: the comment says {match.group(0)!r}, "
            f"the compiler made {found or 'no literal'} of this line"
        )


def prolog_pairs() -> list[tuple[Block, Block]]:
    pairs = []
    for before, block in zip(BLOCKS, BLOCKS[1:]):
        if block.lang == "prolog":
            assert before.lang == "rules", f"{block.where()}: no rules block before it"
            pairs.append((before, block))
    return pairs


@pytest.mark.parametrize("rules,prolog", prolog_pairs(), ids=lambda b: f"line{b.line}")
def test_prolog_export_block(rules: Block, prolog: Block, folder: Path) -> None:
    _, result = compile_block(rules, folder)
    assert result.program is not None, show(rules, result.errors)
    assert program_to_prolog(result.program).strip() == prolog.text.strip(), (
        f"{prolog.where()}: the document's export differs from the compiler's"
    )


def test_json_example_is_what_compile_writes() -> None:
    # The document shows the second clause of this two-line file, compiled as `fam.rules`.
    shown = [b for b in BLOCKS if b.lang == "json"]
    assert len(shown) == 1, "expected one json block in the document"
    text = "parent(tom, bob).\nancestor(X, Y) :- parent(X, Y).\n"
    result = check_rules(texts=[("fam.rules", text)], use_cache=False)
    assert result.program is not None
    assert program_to_json(result.program)["clauses"][1] == json.loads(shown[0].text), (
        f"{shown[0].where()}: the document's clause differs from the compiler's"
    )
