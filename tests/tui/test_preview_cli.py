"""``percscore preview`` from the command line: it needs a terminal and a file path."""

from __future__ import annotations

from pathlib import Path

from percscore.cli.main import main


def test_preview_refuses_to_run_without_a_terminal(short_score: Path, capsys) -> None:
    assert main(["preview", str(short_score)]) == 2  # pytest's stdin is not a terminal
    assert "needs an interactive terminal" in capsys.readouterr().err


def test_preview_of_a_folder_is_a_positioned_error(tmp_path: Path, capsys) -> None:
    assert main(["preview", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"{tmp_path}: error:") and "folder" in err


def test_preview_of_binary_garbage_is_an_error(tmp_path: Path, capsys) -> None:
    p = tmp_path / "noise.pscore"
    p.write_bytes(b"\xff\xfe\x00\x9c" * 64)
    assert main(["preview", str(p)]) == 1
    assert "not a UTF-8 text file" in capsys.readouterr().err


def test_preview_help_lists_the_keys(capsys) -> None:
    try:
        main(["preview", "--help"])
    except SystemExit as e:
        assert e.code == 0
    out = capsys.readouterr().out
    assert "F5 render audio" in out and "percscore preview examples/" in out


def test_preview_of_a_huge_file_is_refused_before_loading_it(tmp_path: Path, capsys) -> None:
    p = tmp_path / "huge.pscore"
    p.write_text("R4 " * 400_000, encoding="utf-8")  # 1.2 MB
    assert main(["preview", str(p)]) == 1
    assert "a score must be under 1 MB" in capsys.readouterr().err


def test_the_stylesheet_is_package_data_beside_the_app() -> None:
    from importlib.resources import files

    from percscore.tui.app import PreviewApp

    css = files("percscore.tui").joinpath(PreviewApp.CSS_PATH)
    assert css.is_file() and "#timeline-box" in css.read_text(encoding="utf-8")
