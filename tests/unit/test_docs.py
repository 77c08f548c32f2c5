"""The documentation's generated parts cannot drift from the code: the configuration
reference lists every schema key with its default, the command-line reference every
subcommand and option, the run-folder page every file; and the provenance marks say what
they should on a fabricated page."""

from __future__ import annotations

import argparse
import ast
import importlib.util
import json
import re
import sys
from pathlib import Path

import pytest

from sloshsph.cli import build_parser
from sloshsph.config import Config, load_config
from sloshsph.provenance import (compare_with_today, numerics_fingerprint, read_record,
                                 record_path, write_record)

ROOT = Path(__file__).resolve().parents[2]
HOOKS = ROOT / "docs" / "hooks"
sys.path.insert(0, str(HOOKS))

import cli_reference  # noqa: E402
import config_reference  # noqa: E402
import provenance_marks  # noqa: E402
import runfolder_reference  # noqa: E402

NOTES = (ROOT / "docs" / "reference" / "configuration-notes.md").read_text(encoding="utf-8")


# ---------------------------------------------------------------- configuration reference

def _schema_defaults() -> dict[str, object]:
    """Dotted key -> default, read from pydantic's JSON schema (not the generator's walk)."""
    schema = Config.model_json_schema()
    defs = schema["$defs"]

    def ref(prop):
        for option in [prop, *prop.get("anyOf", [])]:
            if "$ref" in option:
                return defs[option["$ref"].split("/")[-1]]
            if option.get("type") == "array" and "$ref" in option.get("items", {}):
                return defs[option["items"]["$ref"].split("/")[-1]]
        return None

    out = {}
    for name, prop in schema["properties"].items():
        section = ref(prop)
        if section is None:
            out[name] = prop.get("default", "required")
            continue
        for key, sub in section["properties"].items():
            out[f"{name}.{key}"] = sub.get("default", "required")
            item = ref(sub)
            if item is not None:
                for k, p in item["properties"].items():
                    out[f"{name}.{key}[].{k}"] = p.get("default", "required")
    return out


def _as_written(value) -> str:
    if value == "required":
        return "required"
    if value is None:
        return "none"
    return json.dumps(value)  # TOML and JSON agree on these scalars and arrays


def test_configuration_reference_lists_every_key_with_its_default():
    page = config_reference.render(NOTES)
    rows = {m.group(1): m.group(2) for m in
            re.finditer(r"^\| `([^`]+)` \|[^|]*\|[^|]*\| `?([^|`]*)`? \|", page, re.M)}
    expected = _schema_defaults()
    assert len(expected) > 60  # the walk found the sections, not just the top level
    missing = sorted(set(expected) - set(rows))
    assert not missing, f"keys missing from the reference: {missing}"
    wrong = {k: (rows[k], _as_written(v)) for k, v in expected.items() if rows[k] != _as_written(v)}
    assert not wrong, f"defaults differ (page, schema): {wrong}"


def test_every_number_has_a_unit_and_every_description_one_line():
    for key, info in config_reference.schema_keys():
        description = info.description or ""
        assert description and "\n" not in description and len(description) <= 90, key
        kind = config_reference.type_name(info.annotation)
        if "float" in kind or "integer" in kind:
            unit, _ = config_reference.split_unit(description)
            assert unit, f"{key}: a number needs its unit first ('m, ...'): {description!r}"


def test_allowed_values_show_literal_choices_and_bounds():
    page = config_reference.render(NOTES)
    row = next(line for line in page.splitlines() if line.startswith("| `numerics.kernel` |"))
    assert '"gaussian", "wendland"' in row
    row = next(line for line in page.splitlines() if line.startswith("| `numerics.courant` |"))
    assert "> 0" in row and "≤ 2.8" in row


def test_every_note_names_a_key_and_is_linked():
    keys = {k for k, _ in config_reference.schema_keys()}
    notes = config_reference.note_keys(NOTES)
    assert notes and notes <= keys, sorted(notes - keys)
    page = config_reference.render(NOTES)
    for key in notes:
        assert f"(configuration-notes.md#{key})" in page


# ---------------------------------------------------------------- command-line reference

def _commands(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            yield from action.choices.items()


def test_cli_reference_lists_every_command_and_option():
    parser = build_parser()
    page = cli_reference.render(parser)
    sections = re.split(r"^## ", page, flags=re.M)
    for name, sub in _commands(parser):
        section = next((s for s in sections if s.startswith(f"`sloshsph {name}`")), None)
        assert section is not None, name
        for action in sub._actions:
            for option in action.option_strings:
                if option not in ("-h", "--help"):
                    assert option in section, (name, option)


def test_cli_reference_follows_a_parser_it_has_never_seen():
    # options from a parent parser, a new flag and a nested subcommand, none named here
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--scheduler-file", metavar="FILE", help="from a parent parser")
    parser = argparse.ArgumentParser(prog="tool")
    commands = parser.add_subparsers(dest="command")
    run = commands.add_parser("launch", parents=[common], help="start something")
    run.add_argument("--dry-run", action="store_true", help="say what would run")
    group = run.add_mutually_exclusive_group()
    group.add_argument("--fast", action="store_true", help="quick")
    group.add_argument("--slow", action="store_true", help="careful")
    inner = run.add_subparsers(dest="what").add_parser("twice", help="nested")
    inner.add_argument("--count", type=int, default=2, help="how often (default %(default)s)")
    page = cli_reference.render(parser)
    assert "## `tool launch`" in page and "## `tool launch twice`" in page
    for text in ("--scheduler-file FILE", "--dry-run", "not with `--slow`", "how often (default 2)"):
        assert text in page, text


# ---------------------------------------------------------------- run-folder reference

def test_run_folder_page_names_every_file_and_fills_every_marker():
    from sloshsph.io.runfolder import LOCK_FILE, RUN_FILES, RUN_FOLDERS

    page = (ROOT / "docs" / "reference" / "run-folder.md").read_text(encoding="utf-8")
    for name in (*RUN_FILES, *(f"{f}/" for f in RUN_FOLDERS), LOCK_FILE,
                 *runfolder_reference.netcdf_names()):
        assert f"`{name}`" in page, name
    filled = runfolder_reference.fill(page)
    assert "<!-- generated" not in filled
    for name in runfolder_reference.netcdf_names():
        assert f"### {name}" in page
    # the layouts are the writers' own: eta's units and dimensions as probes.nc has them
    assert "| `eta` | (probe_x, time) | float64 | m |" in filled
    assert "`max_u_over_c0`" in filled and "`dt_acoustic`" in filled


# ---------------------------------------------------------------- provenance

def test_provenance_imports_only_the_standard_library_and_config():
    source = (ROOT / "src" / "sloshsph" / "provenance.py").read_text(encoding="utf-8")
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom):
            name = ("." * node.level) + (node.module or "")
        elif isinstance(node, ast.Import):
            name = node.names[0].name
        else:
            continue
        top = name.lstrip(".").split(".")[0]
        assert name in (".config", "__future__") or top in sys.stdlib_module_names, name


def test_fingerprint_follows_the_numerics_only():
    base = load_config("C47", {"numerics.particles_per_depth": 6})
    assert numerics_fingerprint(base) == numerics_fingerprint(
        load_config("C47", {"numerics.particles_per_depth": 6, "run.threads": 1,
                            "run.periods": 3}))
    assert numerics_fingerprint(base) != numerics_fingerprint(
        load_config("C47", {"numerics.particles_per_depth": 6, "numerics.courant": 1.0}))
    assert numerics_fingerprint(base) != numerics_fingerprint(
        load_config("C47", {"numerics.particles_per_depth": 8}))
    assert re.fullmatch(r"[0-9a-f]{12}", numerics_fingerprint(base))


OVERRIDES = {"numerics.particles_per_depth": 6, "run.periods": 1}


def _figure_with_record(folder: Path, name: str) -> Path:
    png = folder / name
    png.write_bytes(b"\x89PNG fabricated")
    write_record(png, command="python make_figure.py", configs={"run": ("C47", OVERRIDES)},
                 extra={"verdict": "met"})
    return png


def test_write_record_holds_what_recomputes_the_fingerprint(tmp_path):
    png = _figure_with_record(tmp_path, "fig.png")
    assert record_path(png) == tmp_path / "fig.png.json"
    record = read_record(png)
    run = record["configs"]["run"]
    assert run["case"] == "C47" and run["overrides"] == OVERRIDES
    assert run["fingerprint"] == numerics_fingerprint(load_config("C47", OVERRIDES))
    assert run["numerics"]["particles_per_depth"] == 6
    assert record["command"] == "python make_figure.py" and record["extra"] == {"verdict": "met"}
    for key in ("cpu_count", "cpu_model", "load_average_start", "load_average_end"):
        assert key in record["machine"]
    assert {"commit", "dirty", "date"} <= set(record)
    assert compare_with_today(record)["current"]


def _make_older(png: Path, key: str, value) -> None:
    """Pretend the record was written when numerics.<key> defaulted to ``value``."""
    path = record_path(png)
    record = json.loads(path.read_text())
    run = record["configs"]["run"]
    run["numerics"][key] = value
    run["fingerprint"] = "0" * 12
    record["commit"], record["date"] = "abcdef1234567890", "2025-01-02T03:04:05+00:00"
    path.write_text(json.dumps(record))


def _mark(page: str, folder: Path) -> str:
    comparer = provenance_marks.CachedComparer(ROOT)
    return provenance_marks.mark_page(page, folder, folder, folder, comparer)


def test_marks_a_figure_measured_with_older_defaults(tmp_path):
    png = _figure_with_record(tmp_path, "old.png")
    _make_older(png, "courant", 0.5)
    out = _mark("Text.\n\n![an old figure](old.png)\n\nMore.", tmp_path)
    assert '!!! warning "Measured with older defaults (commit abcdef1, 2025-01-02)"' in out
    assert "`numerics.courant` (0.5 then, 2.0 now)" in out
    assert out.index("![an old figure]") < out.index("!!! warning") < out.index("More.")
    # a caption on the figure's next line stays with it: the mark follows the paragraph
    out = _mark("![an old figure](old.png)\n*its caption*\n\nMore.", tmp_path)
    assert out.index("*its caption*") < out.index("!!! warning") < out.index("More.")


def test_leaves_a_current_figure_alone_and_marks_one_without_record(tmp_path):
    _figure_with_record(tmp_path, "current.png")
    (tmp_path / "bare.png").write_bytes(b"\x89PNG no record")
    page = "![now](current.png)\n\n![bare](bare.png)\n\n```\n![in code](bare.png)\n```\n"
    out = _mark(page, tmp_path)
    assert "Measured with older defaults" not in out
    assert out.count('!!! note "no provenance record"') == 1  # not the one in the fence
    assert "`bare.png` has no record" in out


def test_marks_an_included_table_and_not_prose(tmp_path):
    table = tmp_path / "results.md"
    table.write_text("| a | b |\n|---|---|\n| 1 | 2 |\n")
    write_record(table, configs={"run": ("C47", OVERRIDES)})
    _make_older(table, "shifting", "none")
    (tmp_path / "CHANGELOG.md").write_text("# Changelog\n")
    page = '--8<-- "results.md"\n\n--8<-- "CHANGELOG.md"\n'
    out = _mark(page, tmp_path)
    assert '`numerics.shifting` (\'none\' then, \'fickian\' now)' in out
    assert "no provenance record" not in out


def test_a_mark_after_a_table_row_goes_below_the_table(tmp_path):
    (tmp_path / "bare.png").write_bytes(b"\x89PNG")
    out = _mark("| figure |\n|---|\n| ![x](bare.png) |\n| next row |\n\nafter", tmp_path)
    lines = out.splitlines()
    assert lines.index("| next row |") < lines.index('!!! note "no provenance record"')


# ---------------------------------------------------------------- validation/study.py

def _study():
    spec = importlib.util.spec_from_file_location("study", ROOT / "validation" / "study.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _result(**changes):
    res = {"command": "python validation/study.py", "total_wall_s": 60.0, "default_courant": 2.0,
           "dx_convergence": {6: {"rms_vs_finest": 0.05, "mean_max_last_period_over_H": 0.77},
                              8: {"rms_vs_finest": 0.04, "mean_max_last_period_over_H": 0.72},
                              12: {"rms_vs_finest": 0.0, "mean_max_last_period_over_H": 0.69}},
           "dt_convergence_rms": 0.01,
           "still": {"max_abs_eta_over_dx_last_period": 0.03, "max_abs_eta_over_dx_all": 0.04,
                     "summary": {"max_u_over_c0": 6e-4, "density_min": 1000.1,
                                 "density_max": 1002.5}},
           "suite": {"free_decay_period_error": -0.0024, "linear_sway_rms_over_peak": 0.11,
                     "dam_break_front_error_by_T": {"0.381": -0.028, "0.769": 0.0499,
                                                    "1.153": 0.10}}}
    for path, value in changes.items():
        node = res
        *parents, leaf = path.split("/")
        for p in parents:
            node = node[int(p) if p.isdigit() else p]
        node[leaf] = value
    return res


def test_study_verdicts_are_comparisons_with_the_targets():
    study = _study()
    ppds = (6, 8, 12)
    good = study.verdicts(_result(), ppds)
    assert all(good[k] for k in study.TARGETS if k != "dam_break")
    assert not good["dam_break"] and good["dam_break_first_miss"] == "1.153"
    assert not study.verdicts(_result(**{"dx_convergence/8/rms_vs_finest": 0.06}), ppds)["dx_rms"]
    assert not study.verdicts(_result(**{"dt_convergence_rms": 0.03}), ppds)["dt_rms"]  # > 0.5 x 0.04
    assert not study.verdicts(_result(**{"suite/free_decay_period_error": -0.021}), ppds)["free_decay"]
    assert not study.verdicts(_result(**{"dx_convergence/12/mean_max_last_period_over_H": 0.60}),
                              ppds)["dx_max"]  # the second step (0.12) larger than the first
    table = study.table(_result(), ppds, 2, 20)
    assert "| < 0.15 | met |" in table
    assert "not met from T = 1.153 (met at T = 0.381, 0.769)" in table
    # a result read back from results.json has string keys
    assert study.verdicts(json.loads(json.dumps(_result())), ppds) == good


@pytest.mark.parametrize("script", ["validation/study.py", "validation/pressure_noise.py",
                                    "validation/models_cross.py", "benchmarks/accuracy_cost.py"])
def test_figure_scripts_write_a_provenance_record(script):
    assert "write_record(" in (ROOT / script).read_text(encoding="utf-8")


def test_record_names_the_commit_and_whether_the_tree_was_dirty(tmp_path):
    import subprocess

    def git(*args):
        subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args],
                       cwd=tmp_path, check=True, capture_output=True)

    git("init", "-q")
    case = tmp_path / "cases" / "mine.toml"
    case.parent.mkdir()
    case.write_text('name = "mine"\n')
    git("add", "-A")
    git("commit", "-qm", "a case")
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=tmp_path, capture_output=True,
                          text=True, check=True).stdout.strip()
    png = tmp_path / "fig.png"
    png.write_bytes(b"\x89PNG")
    write_record(png, command="x", configs={"run": (str(case), OVERRIDES)})
    record = read_record(png)
    assert record["commit"] == head and record["dirty"] is False
    assert record["configs"]["run"]["case"] == "cases/mine.toml"  # no machine's folders
    assert compare_with_today(record, base=tmp_path)["current"]
    case.write_text('name = "mine"\n[numerics]\ncourant = 1.0\n')  # edited, not committed
    write_record(png, command="x", configs={"run": (str(case), OVERRIDES)})
    assert read_record(png)["dirty"] is True


def test_record_figure_script_records_a_command_made_figure(tmp_path):
    spec = importlib.util.spec_from_file_location("record_figure",
                                                  ROOT / "scripts" / "record_figure.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    png = tmp_path / "probes.png"
    png.write_bytes(b"\x89PNG")
    assert module.main([str(png), "--case", "C47", "--set", "numerics.particles_per_depth=8",
                        "--command", "sloshsph report runs/C47"]) == 0
    run = read_record(png)["configs"]["run"]
    assert run["overrides"] == {"numerics.particles_per_depth": 8}
    assert run["numerics"]["particles_per_depth"] == 8
    assert module.main([str(tmp_path / "absent.png"), "--case", "C47", "--command", "x"]) == 2


def test_no_page_holds_a_control_character():
    # a backslash sequence written through a non-raw Python string (\r, \a, \t, \b, \f, \v)
    # becomes a control character and eats the TeX it began (\rho, \approx, \text, ...);
    # read as bytes, since reading text turns a carriage return into a newline
    texts = [p for p in (ROOT / "docs").rglob("*.md")] + [ROOT / "README.md",
                                                           ROOT / "CHANGELOG.md",
                                                           ROOT / "CONTRIBUTING.md"]
    bad = re.compile(r"[\x00-\x0c\x0e-\x1f\r]")  # tabs too: no page uses one
    found = {str(p.relative_to(ROOT)): [n for n, line in enumerate(
        p.read_bytes().decode("utf-8").split("\n"), 1) if bad.search(line)] for p in texts}
    assert not {k: v for k, v in found.items() if v}
