"""The rule language (paper §2.3, DESIGN.md §4): the grammar (``grammar.lark``), the parser
that builds the AST with source spans (:mod:`~posplan.dsl.parser`,
:mod:`~posplan.dsl.transform`), syntax diagnostics (:mod:`~posplan.dsl.syntax_errors`), how
names and texts are spelled (:mod:`~posplan.dsl.spelling`) and the formatter
(:mod:`~posplan.dsl.formatter`).

May import: ``posplan.errors``, ``posplan.input_files``. Never the compiler or anything
above it: the compiler's term writer builds on :mod:`~posplan.dsl.spelling`, not the other
way round.
"""
