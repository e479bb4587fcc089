"""A writer of syntax trees with random spacing, comments and extra brackets, written
independently of the formatter, for the property tests of ``posplan fmt``."""

from __future__ import annotations

import re

from hypothesis import strategies as st

from posplan.dsl import ast

BINARY = ["+", "-", "*", "/", "//", "mod", "rem", "**", "^"]
COMPARE = ["=", "\\=", "==", "\\==", "is", "<", "=<", ">", ">=", "=:=", "=\\=", "@<", "@>",
           "@=<", "@>="]  # fmt: skip

# `@` stands for a comment's text, made unique when written.
SPACES = [" ", "  ", "\n", "\n\n", "\n      ", " /*@*/ ", " %@\n", " #@\n", "\t"]
ENDS = [".\n", ". ", ".%@\n", ". /*@*/\n", ".\n\n", ".\n%@\n\n/*@\n @*/\n"]
_PLAIN_RE = re.compile(r"[a-z][A-Za-z0-9_]*(?:-[a-z][A-Za-z0-9_]*)*\Z")


class Sloppy:
    """Writes a tree with random spacing, comments and extra brackets (independently of the
    formatter), and remembers the comments it wrote.
    """

    def __init__(self, draw) -> None:
        self.draw = draw
        self.marks: list[str] = []

    def _mark(self, text: str) -> str:
        while "@" in text:
            mark = f"c{len(self.marks)};"
            self.marks.append(mark)
            text = text.replace("@", mark, 1)
        return text

    def ws(self) -> str:
        return self._mark(self.draw(st.sampled_from(SPACES)))

    def end(self) -> str:
        return self._mark(self.draw(st.sampled_from(ENDS)))

    def name(self, name: str, functor: bool = False) -> str:
        if _PLAIN_RE.match(name) and (functor or name not in ("not", "is", "mod", "rem")):
            return name
        if name == "[]" and not functor:
            return "[]"
        escaped = name.replace("\\", "\\\\").replace("'", "''").replace("\n", "\\n")
        return "'" + escaped.replace("\r", "\\r") + "'"

    def term(self, t: ast.Term, bare: bool = False) -> str:
        text = self._term(t)
        if not bare and not isinstance(t, ast.Typed) and self.draw(st.integers(0, 5)) == 0:
            text = f"({self.ws()}{text}{self.ws()})"
        return text

    def _term(self, t: ast.Term) -> str:
        if isinstance(t, ast.Var):
            return t.name
        if isinstance(t, ast.Atom):
            return self.name(t.name)
        if isinstance(t, ast.Number):
            return repr(t.value)
        if isinstance(t, ast.String):
            return '"' + t.value.replace("\\", "\\\\").replace('"', '\\"').replace(
                "\n", "\\n").replace("\r", "\\r") + '"'  # fmt: skip
        if isinstance(t, ast.PartPath):
            return f"{t.owner.name}.{t.part.name}"
        if isinstance(t, ast.Typed):
            return f"{self.term(t.term)}{self.ws()}:{self.ws()}{self.term(t.type)}"
        if isinstance(t, ast.ListTerm):
            text = "[" + self.args(t.items)
            if t.tail is not None:
                text += f"{self.ws()}|{self.ws()}{self.term(t.tail)}"
            return text + "]"
        typed = any(isinstance(a, ast.Typed) for a in t.args)
        if t.functor in ("-", "+") and len(t.args) == 1 and not typed:
            return f"{t.functor}({self.term(t.args[0])})"
        if t.functor in BINARY + COMPARE + [","] and len(t.args) == 2 and not typed:
            if t.functor == ",":  # only here (and after `\\+`) may a comparison go bare
                return f"({self.inner(t.args[0])},{self.ws()}{self.inner(t.args[1])})"
            left, right = self.term(t.args[0]), self.term(t.args[1])
            return f"({left}{self.ws()}{t.functor}{self.ws()}{right})"
        return self.compound(t)

    def compound(self, t: ast.Compound) -> str:
        return self.name(t.functor, functor=True) + "(" + self.args(t.args) + ")"

    def join(self, texts: list[str]) -> str:
        return "".join((f",{self.ws()}" if i else "") + t for i, t in enumerate(texts))

    def args(self, args) -> str:
        return self.join([self.term(a) for a in args])

    def inner(self, t: ast.Term) -> str:
        if isinstance(t, ast.Compound) and t.functor in COMPARE and len(t.args) == 2:
            if not any(isinstance(a, ast.Typed) for a in t.args) and self.draw(st.booleans()):
                return (
                    f"{self.term(t.args[0])}{self.ws()}{t.functor}{self.ws()}{self.term(t.args[1])}"
                )
        return self.term(t)

    def literal(self, lit: ast.Literal) -> str:
        if isinstance(lit, ast.Call):
            return self.term(lit.term)
        if isinstance(lit, ast.Query):
            if lit.prolog:
                return "\\+" + self.ws() + self.inner(lit.term)
            if lit.negated:
                return "?not" + self.ws() + self.term(lit.term)
            text = self.term(lit.term)
            return "?" + (f"({text})" if re.match(r"(not|is|mod|rem)\b", text) else text)
        if isinstance(lit, ast.Comparison):
            return f"{self.term(lit.left)}{self.ws()}{lit.op}{self.ws()}{self.term(lit.right)}"
        text = f"{lit.key}{self.ws()}({self.term(lit.value)})"
        for i, cond in enumerate(lit.conditions):
            text += self.ws() + ("and" if i else "if") + self.ws() + self.literal(cond)
        return text

    def body(self, body) -> str:
        return self.join([self.literal(b) for b in body])

    def meta(self, meta) -> str:
        if not meta:
            return ""
        inside = self.join([f"{m.key}{self.ws()}={self.ws()}{self.term(m.value)}" for m in meta])
        return f"{self.ws()}[{inside}]"

    def item(self, it: ast.Item) -> str:
        if isinstance(it, ast.Directive):
            return ":-" + self.ws() + self.body(it.body) + self.end()
        if isinstance(it, ast.Declaration):
            s = it.subject
            subject = self.compound(s) if isinstance(s, ast.Compound) else self.term(s, True)
            text = f"{it.keyword} {subject}{self.meta(it.meta)}"
            if it.body:
                text += f"{self.ws()}:{self.ws()}{self.body(it.body)}"
            if it.head is not None:
                text += f"{self.ws()}=>{self.ws()}{self.term(it.head)}"
            return text + self.end()
        head = self.term(it.head)
        if it.style == "fact":
            return head + self.end()
        if it.style == "prolog":
            return f"{head}{self.ws()}:-{self.ws()}{self.body(it.body)}{self.end()}"
        body = self.body(it.body)
        if it.style == "paper":
            return f"{body}{self.ws()}{it.arrow}{self.ws()}{head}{self.end()}"
        opening = f"rule {self.name(it.name or '')}{self.meta(it.meta)}{self.ws()}:"
        return f"{opening}{self.ws()}{body}{self.ws()}=>{self.ws()}{head}{self.end()}"
