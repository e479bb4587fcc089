"""The compiler: ``.rules`` files to a :class:`Program` (DESIGN.md §5).

It resolves imports, builds the symbol table, checks names and arities, classifies each body
literal and numbers each clause's variables (:mod:`~posplan.compiler.compile`); it owns the
compiled terms (:mod:`~posplan.compiler.terms`) and their one writer
(:mod:`~posplan.compiler.writer`), the :class:`Program` and what works on a whole program:
its JSON (:mod:`~posplan.compiler.json_io`), its Prolog export
(:mod:`~posplan.compiler.prolog`), agent profiles (:mod:`~posplan.compiler.profiles`) and
goals compiled against its symbols (:mod:`~posplan.compiler.goal`).

May import: ``posplan.dsl``, ``posplan.errors``, ``posplan.input_files``, ``posplan.plugins``.
Never the engine, the planner or anything above them.
"""

from posplan.compiler.compile import Compilation, check_rules, compile_rules, compile_text
from posplan.compiler.program import Program

__all__ = ["Compilation", "Program", "check_rules", "compile_rules", "compile_text"]
