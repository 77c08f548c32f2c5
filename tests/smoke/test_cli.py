"""Command line: exit statuses, messages without tracebacks, ``show`` output that reloads.

The solver is replaced by a fake ``sloshsph.api.run``, so these tests check the
command's contract (arguments, defaults, error mapping) in milliseconds.
"""

from __future__ import annotations

import tomllib
import types
from pathlib import Path

import pytest

from sloshsph.cli import main
from sloshsph.errors import SimulationError
from sloshsph.config import BUILTIN_CASES, Config, load_config


class FakeRunFolderExists(FileExistsError):
    pass


@pytest.fixture
def fake_sim(monkeypatch):
    """Replace ``sloshsph.api.run`` by a fake that records the calls (nothing is solved)."""
    import sloshsph.api

    calls: list[dict] = []
    behaviour: dict = {"raise": None}

    def run(cfg, out, overwrite=False, quiet=False):
        calls.append({"cfg": cfg, "out": Path(out), "overwrite": overwrite, "quiet": quiet})
        if behaviour["raise"] is not None:
            raise behaviour["raise"]
        return types.SimpleNamespace(path=Path(out))

    monkeypatch.setattr(sloshsph.api, "run", run)
    return types.SimpleNamespace(calls=calls, behaviour=behaviour)


def _no_traceback(captured):
    assert "Traceback" not in captured.out + captured.err


# ------------------------------------------------------------------------------ run


def test_run_defaults(fake_sim, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run"]) == 0
    (call,) = fake_sim.calls
    assert isinstance(call["cfg"], Config) and call["cfg"].name == "C47"
    assert call["out"] == Path("runs") / "C47"
    assert (call["overwrite"], call["quiet"]) == (False, False)
    assert str(Path("runs") / "C47") in capsys.readouterr().out


def test_run_options(fake_sim, capsys, tmp_path):
    out = tmp_path / "here"
    code = main(["run", "C48", "--out", str(out), "--set", "run.periods=2",
                 "--set", "motion.omega=2.0", "--overwrite", "--quiet"])
    assert code == 0
    (call,) = fake_sim.calls
    cfg = call["cfg"]
    assert cfg.name == "C48" and cfg.run.periods == 2
    assert cfg.motion.omega == 2.0 and cfg.motion.frequency_ratio is None
    assert call["out"] == out and call["overwrite"] and call["quiet"]
    assert str(out) in capsys.readouterr().out


def test_run_name_override_sets_the_default_folder(fake_sim, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--set", "name=trial"]) == 0
    assert fake_sim.calls[0]["out"] == Path("runs") / "trial"


def test_run_a_toml_file(fake_sim, tmp_path):
    case = tmp_path / "mine.toml"
    case.write_text('[run]\nduration = 0.5\n')
    assert main(["run", str(case), "--out", str(tmp_path / "o")]) == 0
    assert fake_sim.calls[0]["cfg"].run.duration == 0.5


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["run", "--set", "numerics.kernal=wendland"], "numerics.kernal"),
        (["run", "--set", "tank.fill_depth=0.6"], "tank.fill_depth"),
        (["run", "--set", "run.periods"], "run.periods"),
        (["run", "--set", "motion.omega=2", "--set", "motion.period=3"], "motion.period"),
        (["run", "nosuchcase"], "C47"),
    ],
)
def test_run_bad_input_exits_2_without_running(fake_sim, capsys, argv, needle):
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith("sloshsph: error: ") and needle in captured.err
    _no_traceback(captured)
    assert fake_sim.calls == []


def test_run_refuses_a_nonempty_folder(fake_sim, capsys, tmp_path):
    out = tmp_path / "taken"
    out.mkdir()
    (out / "config.toml").write_text("")
    assert main(["run", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--overwrite" in err and "--out" in err
    assert fake_sim.calls == []


def test_run_folder_exists_from_the_solver(fake_sim, capsys, tmp_path):
    fake_sim.behaviour["raise"] = FakeRunFolderExists(str(tmp_path))
    assert main(["run", "--out", str(tmp_path / "x")]) == 2
    captured = capsys.readouterr()
    assert "--overwrite" in captured.err
    _no_traceback(captured)


def test_run_empty_folder_is_fine(fake_sim, tmp_path):
    (tmp_path / "empty").mkdir()
    assert main(["run", "--out", str(tmp_path / "empty")]) == 0


def test_run_unstable_exits_1(fake_sim, capsys, tmp_path):
    fake_sim.behaviour["raise"] = SimulationError("density out of range at t = 1.2 s")
    assert main(["run", "--out", str(tmp_path / "x")]) == 1
    captured = capsys.readouterr()
    assert "density out of range" in captured.err
    _no_traceback(captured)


def test_run_interrupted_exits_130(fake_sim, capsys, tmp_path):
    fake_sim.behaviour["raise"] = KeyboardInterrupt()
    assert main(["run", "--out", str(tmp_path / "x")]) == 130
    _no_traceback(capsys.readouterr())


# --------------------------------------------------------------------- cases, show


def test_cases_lists_every_builtin(capsys):
    assert main(["cases"]) == 0
    out = capsys.readouterr().out
    for name in BUILTIN_CASES:
        assert name in out
    assert "1.028" in out and "0.125" in out


def test_show_round_trips(capsys, tmp_path):
    assert main(["show", "C47", "--set", "motion.omega=2.0", "--set", "run.duration=1.0"]) == 0
    text = capsys.readouterr().out
    parsed = tomllib.loads(text)
    expected = load_config("C47", {"motion.omega": 2.0, "run.duration": 1.0})
    assert parsed["derived"]["omega"] == pytest.approx(2.0)
    assert parsed["derived"]["duration"] == pytest.approx(1.0)
    assert parsed["derived"]["omega1"] == pytest.approx(expected.derived().omega1)
    saved = tmp_path / "config.toml"
    saved.write_text(text)
    assert load_config(saved) == expected
    del parsed["derived"]
    assert Config.model_validate(parsed) == expected


@pytest.mark.parametrize("name", BUILTIN_CASES)
def test_show_every_case(capsys, name):
    assert main(["show", name]) == 0
    assert tomllib.loads(capsys.readouterr().out)["name"] == name


def test_show_bad_input_exits_2(capsys):
    assert main(["show", "C47", "--set", "tank.blocks=[{x=[0,2], y=[0,0.1]}]"]) == 2
    captured = capsys.readouterr()
    assert "tank.blocks" in captured.err
    _no_traceback(captured)


def test_show_syntax_error_names_the_line(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[tank]\nlength = \n")
    assert main(["show", str(bad)]) == 2
    captured = capsys.readouterr()
    assert "line 2" in captured.err
    _no_traceback(captured)


# ------------------------------------------------------------------------- argparse


@pytest.mark.parametrize("argv", [["bogus"], [], ["run", "--bogus"], ["show", "C47", "extra"]])
def test_usage_errors_exit_2(capsys, argv):
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert "usage:" in captured.err
    _no_traceback(captured)


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["--version"]])
def test_help_and_version_exit_0(capsys, argv):
    assert main(argv) == 0
    assert "sloshsph" in capsys.readouterr().out


@pytest.mark.parametrize("module", ["sloshsph", "sloshsph.cli"])
def test_python_dash_m_is_the_command(module):
    import subprocess
    import sys

    from sloshsph.version import __version__

    done = subprocess.run([sys.executable, "-m", module, "--version"], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert __version__ in done.stdout
