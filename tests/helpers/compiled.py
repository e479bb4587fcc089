"""Compiling small rule texts for the Program tests."""

from __future__ import annotations

from pathlib import Path

from posplan.compiler.compile import compile_text
from posplan.compiler.terms import PART, Struct

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "examples" / "paper_rules" / "paper.rules"


def compile_(text: str):
    return compile_text(text, "t.rules", use_cache=False)


def kinds(clause):
    return [lit.kind for lit in clause.body]


def part(owner, name):
    return Struct(PART, (owner, name))
