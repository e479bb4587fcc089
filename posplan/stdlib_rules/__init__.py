"""The standard rule library: ``.rules`` files shipped with posplan (the prelude first),
found by :func:`posplan.compiler.imports.stdlib_dir` and read like any rule file (paper §2.3,
Tables 3-6). Package data; no code.

May import: nothing (package data).
"""
