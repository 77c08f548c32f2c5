"""Bad input, fuzzed: generated TOML case files with unknown keys, wrong types, values out
of range, contradictions and broken syntax each give one message naming the key (or the
line) and exit status 2, never a traceback; generated valid files are accepted.

The keys and their bounds are read from the configuration models, so a key added to
config/schema.py is fuzzed without touching this file. Validation only (``sloshsph show``), apart
from one tiny run at the end.
"""

from __future__ import annotations

import datetime
import json
import math
import os
import re
import tomllib
import types
import typing
from pathlib import Path

import annotated_types as at
import numba
import pytest
import tomli_w
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from sloshsph.cli import main
from sloshsph.config import EXCLUSIVE_GROUPS, Config, load_config
from sloshsph.config.writing import _toml_key, _toml_value

# 60 examples per test in the suite (about 0.3 s each); SLOSHSPH_FUZZ_EXAMPLES=5000 for a
# longer hunt
FUZZ = settings(max_examples=int(os.environ.get("SLOSHSPH_FUZZ_EXAMPLES", "60")), deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


def _section_model(info):
    """The model of a table (also of an optional one, ``PressureConfig | None``), else None."""
    for candidate in (info.annotation, *typing.get_args(info.annotation)):
        if hasattr(candidate, "model_fields"):
            return candidate
    return None


def _leaf_fields():
    """(dotted key, type kind, bounds) of every scalar-like configuration key."""
    out = []
    for section, info in Config.model_fields.items():
        model = _section_model(info)
        items = model.model_fields.items() if model else [(None, info)]
        for name, field in items:
            key = f"{section}.{name}" if name else section
            ann = field.annotation
            args = [a for a in typing.get_args(ann) if a is not type(None)] or [ann]
            base = args[0] if typing.get_origin(ann) in (typing.Union, types.UnionType) else ann
            origin = typing.get_origin(base)
            if origin is typing.Literal:
                kind = ("literal", typing.get_args(base))
            elif origin is tuple:
                kind = ("tuple", None)
            elif origin is list:
                continue  # tank.blocks: covered by test_config.py's block cases
            else:
                kind = ({float: "float", int: "int", bool: "bool", str: "str"}[base], None)
            bounds = {type(m).__name__: getattr(m, type(m).__name__.lower()) for m in field.metadata
                      if isinstance(m, (at.Gt, at.Ge, at.Lt, at.Le))}
            out.append((key, kind, bounds))
    return out


LEAVES = _leaf_fields()
# keys whose booleans are read as the old switch (test_config checks the mapping)
SWITCHES_BEFORE = {"numerics.wall_contact_stages"}
KEYS = {key for key, _, _ in LEAVES}
SECTIONS = [s for s, f in Config.model_fields.items() if _section_model(f) is not None]


def _toml(flat: dict) -> str:
    """A TOML case file from dotted keys: one table per section, every value on one line
    (inline arrays and tables), so that every line is one statement."""
    top = {k: v for k, v in flat.items() if "." not in k}
    sections: dict = {}
    for key, value in flat.items():
        if "." in key:
            section, leaf = key.split(".", 1)
            sections.setdefault(section, {})[leaf] = value
    lines = [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in top.items()]
    for section, values in sections.items():
        lines.append(f"[{_toml_key(section)}]")
        lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in values.items()]
    text = "\n".join(lines) + "\n"
    same = json.dumps(tomllib.loads(text), default=str, sort_keys=True)  # NaN == NaN here
    assert same == json.dumps(tomllib.loads(tomli_w.dumps(_nest(flat))), default=str, sort_keys=True)
    return text


def _nest(flat: dict) -> dict:
    nested: dict = {}
    for key, value in flat.items():
        *tables, leaf = key.split(".")
        node = nested
        for t in tables:
            node = node.setdefault(t, {})
        node[leaf] = value
    return nested


def _show(tmp_path: Path, text: str | bytes, capsys):
    path = tmp_path / "case.toml"
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    status = main(["show", str(path)])
    captured = capsys.readouterr()
    return status, captured, path


def _one_message(status, captured, *needles):
    assert status == 2, captured.out
    err = captured.err
    assert "Traceback" not in err and captured.out == ""
    assert err.startswith("sloshsph: error: ") and err.count("\n") == 1, err
    for needle in needles:
        assert needle in err, (needle, err)
    return err


def _key_in(err: str, key: str) -> bool:
    """The message names ``key`` (or one of its elements, probes.x[0])."""
    return re.search(re.escape(key) + r"(\[\d+\])?(:| and )", err) is not None


# ------------------------------------------------------------------ strategies

names = st.from_regex(r"[a-z][a-z0-9_]{0,11}", fullmatch=True)
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
scalars = st.one_of(st.integers(-10**6, 10**6), finite, st.booleans(),
                    st.text(max_size=8), st.lists(st.integers(0, 3), max_size=3))


def wrong_value(kind):
    """TOML values whose type is not ``kind``."""
    tag, _ = kind
    text = st.text(min_size=0, max_size=10)
    date = st.just(datetime.date(1979, 5, 27))
    table = st.dictionaries(names, st.integers(0, 3), min_size=1, max_size=2)
    numbers = st.one_of(st.integers(-100, 100), finite)
    if tag == "float":
        return st.one_of(text, st.booleans(), date, table, st.lists(finite, min_size=1, max_size=2))
    if tag == "int":
        return st.one_of(text, st.booleans(), finite.filter(lambda v: True), date, table)
    if tag == "bool":
        return st.one_of(numbers, text, date, table)
    if tag in ("str", "literal"):
        return st.one_of(numbers, st.booleans(), date, st.lists(st.integers(), max_size=2), table)
    if tag == "tuple":
        return st.one_of(numbers, text, st.booleans(), table,
                         st.lists(st.one_of(text, st.booleans()), min_size=1, max_size=3))
    raise AssertionError(tag)


def out_of_range():
    """(key, value) with value beyond one bound of a numeric key (or NaN/inf)."""
    options = []
    for key, (tag, _), bounds in LEAVES:
        if tag not in ("float", "int"):
            continue
        ints = tag == "int"
        for name, b in bounds.items():
            if name == "Gt":
                s = st.integers(-10**6, math.floor(b)) if ints else st.floats(max_value=b, allow_nan=False, allow_infinity=False)
            elif name == "Ge":
                s = st.integers(-10**6, math.ceil(b) - 1) if ints else st.floats(max_value=b, exclude_max=True, allow_nan=False, allow_infinity=False)
            elif name == "Le":
                s = st.integers(math.floor(b) + 1, 10**6) if ints else st.floats(min_value=b, exclude_min=True, allow_nan=False, allow_infinity=False)
            else:  # Lt
                s = st.integers(math.ceil(b), 10**6) if ints else st.floats(min_value=b, allow_nan=False, allow_infinity=False)
            options.append(st.tuples(st.just(key), s))
        if not ints:  # allow_inf_nan=False: NaN and inf are out of every range
            options.append(st.tuples(st.just(key), st.sampled_from([math.nan, math.inf, -math.inf])))
    return st.one_of(options)


@st.composite
def valid_flat(draw):
    """A consistent configuration as dotted keys (a random subset of the keys)."""
    flat: dict = {}
    length = draw(st.floats(0.2, 3.0))
    height = draw(st.floats(0.2, 1.0))
    depth = draw(st.floats(0.01, 0.45 * height))
    flat.update({"name": draw(st.from_regex(r"[A-Za-z0-9_-]{1,12}", fullmatch=True)),
                 "tank.length": length, "tank.height": height, "tank.fill_depth": depth,
                 "probes.x": draw(st.lists(st.floats(0, length), min_size=1, max_size=5))})
    optional = {
        "description": st.text(max_size=20),
        "fluid.density": st.floats(500, 2000), "fluid.gravity": st.floats(1, 20),
        "motion.kind": st.sampled_from(["none", "sway"]),
        "motion.amplitude": st.floats(0, 0.1), "motion.phase": st.floats(-3, 3),
        "motion.start": st.sampled_from(["rest_in_lab", "rest_in_tank"]),
        "motion.ramp_periods": st.floats(0, 3),
        "numerics.kernel": st.sampled_from(["gaussian", "wendland"]),
        "numerics.smoothing_ratio": st.floats(1.0, 3.0), "numerics.courant": st.floats(0.05, 2.8),
        "numerics.viscosity_alpha": st.floats(0, 0.5), "numerics.filter": st.sampled_from(["mls", "delta", "none"]),
        "numerics.filter_interval": st.integers(1, 50), "numerics.sound_speed_factor": st.floats(1, 40),
        "run.threads": st.integers(0, 8), "probes.interval": st.floats(1e-4, 0.1),
        "output.snapshot_interval": st.floats(0, 1), "output.surface_interval": st.floats(0, 1),
        "output.vtk": st.booleans(), "checkpoint.interval": st.floats(0, 10),
        "checkpoint.wall_interval": st.floats(0, 600),
        "watchdog.density_band": st.tuples(st.floats(0.01, 0.99), st.floats(1.01, 5)).map(list),
        "watchdog.max_speed_over_c0": st.floats(0.01, 5), "watchdog.dt_min_ratio": st.floats(1e-6, 0.5),
        "initial.standing_wave_amplitude": st.floats(-0.9 * depth, 0.9 * depth).filter(
            lambda a: depth + abs(a) < height),
    }
    for key in draw(st.lists(st.sampled_from(sorted(optional)), unique=True, max_size=12)):
        flat[key] = draw(optional[key])
    freq = draw(st.sampled_from([None, "motion.frequency_ratio", "motion.omega", "motion.period"]))
    if freq:
        flat[freq] = draw(st.floats(0.1, 10))
    if draw(st.booleans()):
        flat["numerics.particles_per_depth"] = draw(st.integers(4, 40))
    else:
        flat["numerics.dx"] = draw(st.floats(depth / 40, depth / 4))
    flat[draw(st.sampled_from(["run.periods", "run.duration"]))] = draw(st.floats(0.01, 50))
    return flat


# ------------------------------------------------------------------ the fuzz tests


@FUZZ
@given(flat=valid_flat())
def test_valid_files_are_accepted(tmp_path_factory, capsys, flat):
    tmp = tmp_path_factory.mktemp("valid")
    status, captured, path = _show(tmp, _toml(flat), capsys)
    assert status == 0, captured.err
    shown = tomllib.loads(captured.out)  # the resolved configuration, reloadable
    saved = tmp / "shown.toml"
    saved.write_text(captured.out)
    assert load_config(saved) == load_config(path)
    for key, value in flat.items():
        section, _, leaf = key.rpartition(".")
        got = shown[section][leaf] if section else shown[key]
        assert got == pytest.approx(value) if isinstance(value, float) else got == value, key


@FUZZ
@given(where=st.sampled_from([""] + SECTIONS), key=names, value=scalars,
       base=st.sampled_from([{}, {"name": "fuzz", "tank.length": 2.0}]))
def test_unknown_keys_are_named(tmp_path_factory, capsys, where, key, value, base):
    dotted = f"{where}.{key}" if where else key
    assume(dotted not in KEYS and key not in SECTIONS and dotted not in ("name", "description"))
    status, captured, _ = _show(tmp_path_factory.mktemp("unknown"), _toml({**base, dotted: value}), capsys)
    err = _one_message(status, captured, "unknown key")
    assert _key_in(err, dotted), err


@FUZZ
@given(data=st.data())
def test_wrong_types_are_named(tmp_path_factory, capsys, data):
    key, kind, _ = data.draw(st.sampled_from(LEAVES))
    value = data.draw(wrong_value(kind))
    if kind[0] == "int":
        assume(not isinstance(value, int) or isinstance(value, bool))
    if key in SWITCHES_BEFORE:
        # a key that was a true/false switch before it had named forms: the booleans are
        # its old spellings (config.toml files of earlier runs), not wrong types
        assume(not isinstance(value, bool))
    status, captured, _ = _show(tmp_path_factory.mktemp("type"), _toml({key: value}), capsys)
    err = _one_message(status, captured)
    assert _key_in(err, key), err


@FUZZ
@given(item=out_of_range())
def test_out_of_range_values_are_named(tmp_path_factory, capsys, item):
    key, value = item
    status, captured, _ = _show(tmp_path_factory.mktemp("range"), _toml({key: value}), capsys)
    err = _one_message(status, captured)
    assert _key_in(err, key), err


@st.composite
def contradiction(draw):
    """(flat config, keys one of which the message must name)."""
    kind = draw(st.sampled_from(["alternatives", "depth", "band", "probe", "wave", "dx", "block",
                                 "sensor"]))
    if kind == "alternatives":
        group = draw(st.sampled_from([g for g in EXCLUSIVE_GROUPS if "tank.blocks" not in g]))
        a, b = draw(st.lists(st.sampled_from(group), min_size=2, max_size=2, unique=True))
        values = {"numerics.particles_per_depth": 10, "numerics.dx": 0.005}
        return {a: values.get(a, 1.5), b: values.get(b, 2.5)}, (a, b)
    height = draw(st.floats(0.1, 1.0))
    if kind == "depth":  # the fill depth at or above the walls
        return {"tank.height": height, "tank.fill_depth": draw(st.floats(height, 10 * height))}, ("tank.fill_depth",)
    if kind == "band":
        lo = draw(st.floats(0.0, 3.0))
        hi = draw(st.floats(0.0, 3.0))
        assume(not (0 < lo < 1 < hi))
        return {"watchdog.density_band": [lo, hi]}, ("watchdog.density_band",)
    if kind == "probe":
        length = draw(st.floats(0.2, 3.0))
        x = draw(st.one_of(st.floats(length, 10 * length, exclude_min=True), st.floats(-10.0, 0.0, exclude_max=True)))
        return {"tank.length": length, "probes.x": [0.5 * length, x]}, ("probes.x",)
    if kind == "wave":  # a trough through the floor
        depth = draw(st.floats(0.01, 0.2))
        a = draw(st.floats(depth, 10 * depth)) * draw(st.sampled_from([1, -1]))
        return {"tank.fill_depth": depth, "initial.standing_wave_amplitude": a}, ("initial.standing_wave_amplitude",)
    if kind == "sensor":  # a pressure sensor inside the liquid or outside the tank
        x = draw(st.floats(-1.0, 2.0))
        y = draw(st.floats(-1.0, 1.0))
        assume(min(abs(x), abs(1.0 - x), abs(y), abs(0.5 - y)) > 1e-6)
        return {"tank.length": 1.0, "tank.height": 0.5,
                "pressure.points": [[0.0, 0.01], [x, y]]}, ("pressure.points",)
    if kind == "dx":  # fewer than 4 particles across the depth
        depth = draw(st.floats(0.01, 0.2))
        return {"tank.fill_depth": depth, "numerics.dx": draw(st.floats(depth / 4, depth, exclude_min=True))}, ("numerics.dx",)
    x0 = draw(st.floats(0.0, 0.9))
    return ({"tank.length": 1.0, "tank.blocks": [{"x": [x0, draw(st.floats(1.0, 3.0, exclude_min=True))],
                                                  "y": [0.0, 0.1]}]}, ("tank.blocks",))


@FUZZ
@given(item=contradiction())
def test_contradictions_are_named(tmp_path_factory, capsys, item):
    flat, keys = item
    status, captured, _ = _show(tmp_path_factory.mktemp("contra"), _toml(flat), capsys)
    err = _one_message(status, captured)
    assert any(_key_in(err, k) for k in keys), (keys, err)


CORRUPTIONS = {
    "double_eq": lambda line: line.replace("=", "= =", 1) if "=" in line else line + " = = 1",
    "no_eq": lambda line: line.replace(" = ", " ", 1) if " = " in line else "key 1",
    "unterminated": lambda line: (line.split("=")[0] + '= "abc') if "=" in line else line + ' "',
    "open_header": lambda line: "[" + line.strip("[]").split(" ")[0],
    "junk": lambda line: line + " junk",
    "bad_number": lambda line: (line.split("=")[0] + "= 1.2.3") if "=" in line else line + " x = 1.2.3",
}


@FUZZ
@given(flat=valid_flat(), data=st.data())
def test_syntax_errors_name_the_line(tmp_path_factory, capsys, flat, data):
    # TOML ends lines at "\n" only; str.splitlines also splits at "\x85", "\u2028", ...
    # which a generated description may hold
    lines = _toml(flat).split("\n")
    index = data.draw(st.sampled_from([i for i, line in enumerate(lines) if line.strip()]))
    how = data.draw(st.sampled_from(sorted(CORRUPTIONS) + ["duplicate"]))
    if how == "duplicate":  # a key or a table given twice: the error is at the second
        lines.insert(index + 1, lines[index])
        line_no = index + 2
    else:
        lines[index] = CORRUPTIONS[how](lines[index])
        line_no = index + 1
    status, captured, path = _show(tmp_path_factory.mktemp("syntax"), "\n".join(lines) + "\n", capsys)
    err = _one_message(status, captured, str(path), "invalid TOML")
    assert re.search(rf"\bline {line_no}\b", err), (how, line_no, err)


@FUZZ
@given(flat=valid_flat(), data=st.data())
def test_bytes_that_are_not_utf8_name_the_line(tmp_path_factory, capsys, flat, data):
    lines = _toml(flat).encode().splitlines()
    index = data.draw(st.integers(0, len(lines) - 1))
    lines[index] = lines[index] + b" \xff\xfe"
    status, captured, _ = _show(tmp_path_factory.mktemp("bytes"), b"\n".join(lines) + b"\n", capsys)
    _one_message(status, captured, "not UTF-8", f"line {index + 1})")


def test_empty_probe_list_is_rejected_at_validation(tmp_path, capsys):
    status, captured, _ = _show(tmp_path, "[probes]\nx = []\n", capsys)
    err = _one_message(status, captured)
    assert _key_in(err, "probes.x") and "at least 1" in err


@pytest.mark.parametrize("key, name, registered", [
    ("numerics.integrator", "euler", "rk4"),
    ("numerics.scheme", "wcsph", "csph"),
])
def test_run_with_an_unregistered_name_exits_2_listing_the_registered(tmp_path, capsys, key,
                                                                     name, registered):
    status = main(["run", "C47", "--out", str(tmp_path / "run"), "--quiet",
                   "--set", f'{key}="{name}"'])
    err = _one_message(status, capsys.readouterr(), f"registered: {registered}", repr(name))
    assert _key_in(err, key)
    assert not (tmp_path / "run").exists()  # refused before anything was written


# ------------------------------------------------------------------ and a tiny run


@pytest.fixture
def one_thread():
    before = numba.get_num_threads()
    yield
    numba.set_num_threads(before)


@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(kernel=st.sampled_from(["gaussian", "wendland"]), courant=st.floats(0.2, 0.8),
       smoothing=st.floats(1.2, 1.6), filter_=st.sampled_from(["mls", "delta", "none"]))
def test_a_tiny_valid_file_runs_a_few_steps(tmp_path_factory, capsys, one_thread,
                                            kernel, courant, smoothing, filter_):
    tmp = tmp_path_factory.mktemp("tiny")
    flat = {"name": "tiny", "tank.length": 0.2, "tank.fill_depth": 0.04, "motion.kind": "none",
            "numerics.particles_per_depth": 4, "numerics.kernel": kernel,
            "numerics.courant": courant, "numerics.smoothing_ratio": smoothing,
            "numerics.filter": filter_, "run.duration": 0.002, "run.threads": 1,
            "probes.x": [0.1], "output.snapshot_interval": 0.001}
    path = tmp / "tiny.toml"
    path.write_text(_toml(flat))
    assert main(["run", str(path), "--out", str(tmp / "run"), "--quiet"]) == 0, capsys.readouterr().err
    summary = json.loads((tmp / "run" / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["steps"] >= 2
