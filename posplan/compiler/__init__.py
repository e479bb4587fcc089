"""The compiler: ``.rules`` files to a :class:`Program` (DESIGN.md §5)."""

from posplan.compiler.compile import Compilation, check_rules, compile_rules, compile_text
from posplan.compiler.program import Program

__all__ = ["Compilation", "Program", "check_rules", "compile_rules", "compile_text"]
