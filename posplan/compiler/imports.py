"""Finding the files a program is made of: imports, the prelude, the standard library.

``import name.`` looks for ``name.rules`` in the standard library, then in the folders of the
search path, then in the importing file's folder; ``import "path/file.rules".`` does the same
with a path, and a path that starts with ``./`` or ``../`` is taken from the importing file's
folder only. Every file imports the prelude (``stdlib_rules/prelude.rules``: the declarations
of the standard relations, constraints, parts and primitives) unless it says ``no prelude.``.
A cycle of imports is an error that names the cycle.

An import may only reach a file inside the *allowed folders* (DESIGN.md §11: a rule file
handed to posplan must not make it read any file on the machine): the folders of the root
files (those named on the command line, or a task file's ``rules``, each with every folder
below it), the standard library, and the folders of the search path (``--path``). Links are
resolved first. An absolute path or a ``..`` that climbs out of them is the error
``import-outside`` at the import, saying which folder to pass with ``--path``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from posplan.dsl import ast
from posplan.dsl.parser import read_source
from posplan.dsl.source import Source
from posplan.errors import Diagnostic, SourceError, UsageError, close_names
from posplan.input_files import is_inside

STDLIB_LABEL = "<stdlib>"
PRELUDE = "prelude"


def stdlib_dir() -> Path:
    return Path(str(resources.files("posplan.stdlib_rules")))


@dataclass(frozen=True, slots=True)
class LoadedFile:
    """A parsed file of the program, with the name messages use for it."""

    source: Source
    tree: ast.RuleFile
    stdlib: bool


def display_name(path: Path) -> str:
    """Standard-library files are shown as ``<stdlib>/name.rules``, never as a machine path."""
    try:
        return f"{STDLIB_LABEL}/{path.resolve().relative_to(stdlib_dir().resolve())}"
    except ValueError:
        return str(path)


class Loader:
    """Loads root files and, depth first, everything they import (each file once), keeping
    every import inside :attr:`allowed` (the stdlib, the search path, the root files' folders).
    """

    def __init__(
        self,
        parse: Callable[[Source], ast.RuleFile],
        search_path: Iterable[str | Path] = (),
    ) -> None:
        self.parse = parse
        self.search_path = [Path(p) for p in search_path]
        self.allowed: list[Path] = [stdlib_dir(), *self.search_path]
        self.files: list[LoadedFile] = []
        self.diagnostics: list[Diagnostic] = []
        self._done: set[Path] = set()
        self._stack: list[Path] = []

    def allow(self, folders: Iterable[Path]) -> None:
        """Let imports read ``folders`` (and the folders below): a caller that loads several
        root files names all their folders first, so that the first may import from the last.
        """
        for folder in folders:
            if folder not in self.allowed:
                self.allowed.append(folder)

    def load(self, path: Path, source: Source | None = None) -> None:
        """Load the root file ``path`` (its text is ``source`` if given, else the file's):
        its folder joins the allowed folders.
        """
        self.allow([path.parent])
        self._load(path, source)

    def _load(self, path: Path, source: Source | None = None) -> None:
        resolved = path.resolve()
        if resolved in self._done:
            return
        if source is None:
            source = read_source(path)
            source.path = display_name(path)
        tree = self.parse(source)
        self._stack.append(resolved)
        if not any(_is_no_prelude(i) for i in tree.items):
            self._load(stdlib_dir() / f"{PRELUDE}.rules")
        for item in tree.items:
            if isinstance(item, ast.Declaration) and item.keyword == "import":
                self._import(item, path, source)
            elif isinstance(item, ast.Declaration) and item.keyword == "no":
                if not _is_no_prelude(item):
                    self._error(
                        source,
                        item.subject.span,
                        "bad-option",
                        "the only `no` declaration is `no prelude.`",
                    )
        self._stack.pop()
        self._done.add(resolved)
        stdlib = source.path.startswith(STDLIB_LABEL)
        self.files.append(LoadedFile(source, tree, stdlib))

    def _import(self, item: ast.Declaration, importer: Path, source: Source) -> None:
        subject = item.subject
        if isinstance(subject, ast.Atom):
            wanted = subject.name + ".rules"
        elif isinstance(subject, ast.String):
            wanted = subject.value
        else:
            self._error(
                source,
                subject.span,
                "bad-import",
                "import a library by name (`import reach.`) or a file by path "
                '(`import "my/rules.rules".`)',
            )
            return
        found = self._resolve(wanted, importer.parent)
        if found is None:
            places = self._places(wanted, importer.parent)
            where = ", ".join(_place_name(p) for p in places)
            hint = _import_hint(wanted, places, isinstance(subject, ast.String))
            self._error(
                source,
                subject.span,
                "missing-import",
                f"cannot find `{wanted}` to import; looked in {where}",
                hint,
            )
            return
        if not is_inside(found, self.allowed):
            message = (
                f"`{wanted}` is outside the folders an import may read (the folders of the "
                "files given, the standard library and the --path folders)"
            )
            hint = f"pass its folder with --path {found.resolve().parent} to allow it"
            self._error(source, subject.span, "import-outside", message, hint)
            return
        resolved = found.resolve()
        if resolved in self._stack:
            cycle = self._stack[self._stack.index(resolved) :] + [resolved]
            names = " → ".join(
                display_name(p) if p.is_relative_to(stdlib_dir().resolve()) else p.name
                for p in cycle
            )
            hint = "move what both files need into a third file that both import"
            self._error(source, subject.span, "import-cycle", f"import cycle: {names}", hint)
            return
        try:
            self._load(found)
        except SourceError as exc:
            self.diagnostics.extend(exc.diagnostics)
        except UsageError as exc:  # unreadable: say so at the import that wanted it
            self._error(source, subject.span, "unreadable-import", str(exc))

    def _resolve(self, wanted: str, folder: Path) -> Path | None:
        candidate = Path(wanted)
        if candidate.is_absolute():
            return candidate if candidate.is_file() else None
        for place in self._places(wanted, folder):
            path = place / candidate
            if path.is_file():
                return path
        return None

    def _places(self, wanted: str, folder: Path) -> list[Path]:
        """The folders searched for ``wanted``, in order."""
        if wanted.startswith(("./", "../")):
            return [folder]
        return [stdlib_dir(), *self.search_path, folder]

    def _error(
        self, source: Source, span: ast.Span, code: str, message: str, hint: str | None = None
    ) -> None:
        self.diagnostics.append(source.diagnostic("error", code, message, span, hint=hint))


def _place_name(place: Path) -> str:
    if place == stdlib_dir():
        return "the standard library"
    return "this folder" if str(place) == "." else str(place)


def _import_hint(wanted: str, places: list[Path], quoted: bool) -> str:
    """A "did you mean" among the ``.rules`` files the import could have named."""
    wanted_path = Path(wanted)
    stem = wanted_path.name.removesuffix(".rules")
    found: dict[str, str] = {}
    for place in places:
        folder = place / wanted_path.parent
        if folder.is_dir():
            for f in sorted(folder.glob("*.rules")):
                found.setdefault(f.stem, (wanted_path.parent / f.name).as_posix())
    close = close_names(stem, found)
    if close:
        spelled = f'import "{found[close[0]]}".' if quoted else f"import {close[0]}."
        return f"did you mean `{spelled}`?"
    if quoted:
        return "check the path: one that starts with `./` or `../` is read from this file's folder"
    return "check the name, or give the file's path in quotes"


def _is_no_prelude(item: ast.Item) -> bool:
    return (
        isinstance(item, ast.Declaration)
        and item.keyword == "no"
        and isinstance(item.subject, ast.Atom)
        and item.subject.name == "prelude"
    )
