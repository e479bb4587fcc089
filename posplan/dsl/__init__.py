"""The rule language: grammar, parser, AST, diagnostics and formatter (paper §2.3)."""
