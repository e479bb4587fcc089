"""Imports stay inside the allowed folders: the folders of the files given, the standard
library and the search path (``--path``). Anything else is ``import-outside`` at the import.
"""

from __future__ import annotations

from pathlib import Path

from posplan.cli.main import main
from posplan.compiler.compile import check_rules

LIB = "shared(1).\n"


def layout(tmp_path: Path, import_line: str) -> tuple[Path, Path]:
    """``project/main.rules`` holding ``import_line``, and ``shared/lib.rules`` beside it."""
    (tmp_path / "shared").mkdir()
    (tmp_path / "shared" / "lib.rules").write_text(LIB)
    (tmp_path / "project").mkdir()
    main_file = tmp_path / "project" / "main.rules"
    main_file.write_text(f"% uses the shared facts\n{import_line}\nmine(1).\n")
    return main_file, tmp_path / "shared"


def only_error(result):
    assert result.program is None
    (error,) = result.errors
    return error


def test_dotdot_out_of_the_folder(tmp_path):
    main_file, shared = layout(tmp_path, 'import "../shared/lib.rules".')
    error = only_error(check_rules([main_file], use_cache=False))
    assert (error.code, error.line, error.column) == ("import-outside", 2, 8)
    assert error.message == (
        "`../shared/lib.rules` is outside the folders an import may read (the folders of the "
        "files given, the standard library and the --path folders)"
    )
    assert error.hint == f"pass its folder with --path {shared} to allow it"
    assert error.path == str(main_file)


def test_absolute_path_out_of_the_folder(tmp_path):
    main_file, shared = layout(tmp_path, "")
    main_file.write_text(f'import "{shared / "lib.rules"}".\n')
    error = only_error(check_rules([main_file], use_cache=False))
    assert (error.code, error.line, error.column) == ("import-outside", 1, 8)


def test_system_file_is_never_read(tmp_path):
    main_file, _ = layout(tmp_path, 'import "/etc/hostname".')
    error = only_error(check_rules([main_file], use_cache=False))
    assert error.code in ("import-outside", "missing-import")
    assert error.code == "import-outside" or not Path("/etc/hostname").exists()


def test_search_path_allows_it(tmp_path):
    main_file, shared = layout(tmp_path, 'import "../shared/lib.rules".')
    result = check_rules([main_file], search_path=[shared], use_cache=False)
    assert result.program is not None, [d.render() for d in result.errors]


def test_another_root_file_allows_its_folder(tmp_path):
    main_file, shared = layout(tmp_path, 'import "../shared/lib.rules".')
    result = check_rules([shared / "lib.rules", main_file], use_cache=False)
    assert result.program is not None


def test_subfolders_and_the_stdlib_are_inside(tmp_path):
    main_file, _ = layout(tmp_path, 'import "sub/helper.rules".\nimport reaching.')
    (main_file.parent / "sub").mkdir()
    # A nested import may climb back up as long as it stays in the root's folder.
    (main_file.parent / "sub" / "helper.rules").write_text('import "../more.rules".\nh(1).\n')
    (main_file.parent / "more.rules").write_text("m(1).\n")
    result = check_rules([main_file], use_cache=False)
    assert result.program is not None, [d.render() for d in result.errors]


def test_a_link_out_of_the_folder_is_outside(tmp_path):
    main_file, shared = layout(tmp_path, 'import "lib.rules".')
    (main_file.parent / "lib.rules").symlink_to(shared / "lib.rules")
    assert only_error(check_rules([main_file], use_cache=False)).code == "import-outside"


def test_nested_import_climbing_out(tmp_path):
    main_file, _ = layout(tmp_path, 'import "sub/helper.rules".')
    (main_file.parent / "sub").mkdir()
    (main_file.parent / "sub" / "helper.rules").write_text('import "../../shared/lib.rules".\n')
    error = only_error(check_rules([main_file], use_cache=False))
    assert error.code == "import-outside"
    assert error.path == str(main_file.parent / "sub" / "helper.rules")


def test_posplan_check_reports_it_and_path_fixes_it(tmp_path, capsys):
    main_file, shared = layout(tmp_path, 'import "../shared/lib.rules".')
    assert main(["check", str(main_file)]) == 2
    err = capsys.readouterr().err
    assert f"{main_file}:2:8: error: `../shared/lib.rules` is outside the folders" in err
    assert f"= help: pass its folder with --path {shared} to allow it" in err
    assert main(["check", str(main_file), "--path", str(shared)]) == 0


def test_the_first_root_file_may_import_from_the_last_ones_folder(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    (tmp_path / "a" / "main.rules").write_text('import "../b/lib.rules".\nuse :- lib.\n')
    (tmp_path / "b" / "lib.rules").write_text("lib.\n")
    (tmp_path / "b" / "other.rules").write_text("other.\n")
    roots = [tmp_path / "a" / "main.rules", tmp_path / "b" / "other.rules"]
    result = check_rules(roots, use_cache=False)
    assert result.program is not None, [d.message for d in result.diagnostics]
    alone = check_rules(roots[:1], use_cache=False)
    assert alone.program is None
    assert any("--path" in (d.hint or "") + d.message for d in alone.diagnostics)
