import subprocess
import sys

from percscore import __version__
from percscore.cli.main import build_parser, main


def run(*args):
    return subprocess.run([sys.executable, "-m", "percscore", *args], capture_output=True, text=True)


def test_version():
    r = run("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"percscore {__version__}"


def test_no_command_is_a_usage_error():
    r = run()
    assert r.returncode == 2 and "COMMAND" in r.stderr


def test_every_subcommand_has_help_with_examples():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert "render" in sub.choices
    for name, p in sub.choices.items():
        assert p.epilog and "percscore " + name in p.epilog, f"{name} --help lacks examples"


def test_render_rejects_missing_score_with_exit_1(tmp_path, capsys):
    code = main(["render", str(tmp_path / "nope.pscore"), "-o", str(tmp_path / "x.wav")])
    err = capsys.readouterr().err
    assert code == 1 and "nope.pscore: error: no such score file" in err and "Traceback" not in err
    assert not (tmp_path / "x.wav").exists()
