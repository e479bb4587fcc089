"""How the terminals of ``grammar.lark`` are named in a syntax error, as a rule writer sees
them (`` `.` `` rather than ``END``): the one table of names, and the list of what a parser
expected, with the terms and the operators each said once (DESIGN.md §4, diagnostics).
"""

from __future__ import annotations

#: Each terminal's name in a message, in the order in which expected terminals are listed.
TERMINAL_NAMES = {
    "COMMA": "`,`",
    "END": "`.` (the end of the clause)",
    "RPAR": "`)`",
    "RSQB": "`]`",
    "BAR": "`|`",
    "COLON": "`:`",
    "NECK": "`:-`",
    "IMPLIES": "`=>`",
    "IF": "`if`",
    "AND": "`and`",
    "QMARK": "`?`",
    "NAF": "`\\+`",
    "NOT": "`not`",
    "SLASH": "`/`",
    "LPAR": "`(`",
    "LSQB": "`[`",
    "COMPARE": "a comparison",
    "EQUALS": "`=`",
    "IS": "`is`",
    "PLUS": "`+`",
    "MINUS": "`-`",
    "MULOP": "an operator",
    "MOD": "`mod`",
    "REM": "`rem`",
    "POWOP": "`**`",
    "PATHDOT": "`.` before a part name",
    "VAR": "a variable",
    "ATOM": "a name",
    "QATOM": "a quoted name",
    "FUNCTOR": "a compound term",
    "INT": "a number",
    "FLOAT": "a number",
    "STRING": "a string",
    "$END": "the end of the file",
}
# The order in which expected terminals are listed: punctuation a writer forgets first.
_ORDER = list(TERMINAL_NAMES)

# Terms can begin with any of these; listing them one by one would only be noise.
TERM_START = {"VAR", "ATOM", "QATOM", "FUNCTOR", "INT", "FLOAT", "STRING", "LSQB", "LPAR"}
# Infix operators: after a complete term almost all are possible, so they are one entry.
_OPERATORS = {
    "COMPARE",
    "EQUALS",
    "IS",
    "PLUS",
    "MINUS",
    "MULOP",
    "MOD",
    "REM",
    "POWOP",
    "SLASH",
}


def expected_text(names: set[str]) -> str:
    """The terminals ``names`` a parser would have accepted, as a rule writer reads them:
    ``a term, `,` or `.` (the end of the clause)``; the empty text for none.
    """
    shown: list[str] = []
    if names & TERM_START:
        # A term may begin with a sign, so `+` and `-` say nothing more than "a term".
        shown.append("a term")
        names = names - {"PLUS", "MINUS"}
    operators = names & _OPERATORS
    if len(operators) > 2:
        names = names - _OPERATORS
    if names != {"PATHDOT"}:
        names = names - {"PATHDOT"}
    for name in sorted(names - TERM_START, key=lambda n: _ORDER.index(n) if n in _ORDER else 99):
        label = TERMINAL_NAMES.get(name)
        if label and label not in shown:
            shown.append(label)
    if len(operators) > 2:
        shown.append("an operator")
    if not shown:
        return ""
    if len(shown) == 1:
        return shown[0]
    return ", ".join(shown[:-1]) + " or " + shown[-1]
