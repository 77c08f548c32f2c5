"""``sloshsph rao --depth-ratios``: the grid sweep's members, names and parsing, and its
plots from fake rows (no solver runs here; tests/smoke/test_rao_grid.py runs one)."""

from __future__ import annotations

from pathlib import Path

import pytest

from sloshsph.cli import main
from sloshsph.errors import ConfigError
from sloshsph.sweeps.rao import RAO_DEFAULTS, parse_ratios, plot_occurrence
from sloshsph.sweeps.rao_grid import grid_marker_size, plot_rao_grid, rao_grid_sweep

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_grid_members_are_the_product_depth_slowest():
    sweep = rao_grid_sweep(parse_ratios("0.03:0.15:3", key="--depth-ratios"), 0.03,
                           [0.9, 1.0], {"numerics.scheme": "swe"})
    names = [m.name for m in sweep.members]
    assert names == ["fill_depth-0.03_frequency_ratio-0.9", "fill_depth-0.03_frequency_ratio-1.0",
                     "fill_depth-0.09_frequency_ratio-0.9", "fill_depth-0.09_frequency_ratio-1.0",
                     "fill_depth-0.15_frequency_ratio-0.9", "fill_depth-0.15_frequency_ratio-1.0"]
    cfg = sweep.members[2].config
    assert cfg.tank.fill_depth == pytest.approx(0.09) and cfg.motion.amplitude == pytest.approx(0.03)
    assert cfg.run.periods == RAO_DEFAULTS["run.periods"] and cfg.numerics.scheme == "swe"
    assert sweep.out == Path("sweeps") / "rao-h0.03-0.15x3-a0.03"


def test_grid_scales_with_the_tank_length_and_refuses_a_fixed_depth():
    sweep = rao_grid_sweep([0.05], 0.02, [1.0], {"tank.length": 2.0})
    cfg = sweep.members[0].config
    assert (cfg.tank.fill_depth, cfg.motion.amplitude) == (pytest.approx(0.1), pytest.approx(0.04))
    with pytest.raises(ConfigError) as e:
        rao_grid_sweep([0.05], 0.03, [1.0], {"tank.fill_depth": 0.1})
    assert e.value.key == "tank.fill_depth"
    with pytest.raises(ConfigError):
        rao_grid_sweep([], 0.03, [1.0])


@pytest.mark.parametrize("text", ["0.03:0.1", "x", "0.03,-0.1", "0.03:0.1:0"])
def test_bad_depth_ratios_name_the_option(text):
    with pytest.raises(ConfigError) as e:
        parse_ratios(text, key="--depth-ratios")
    assert e.value.key == "--depth-ratios"


def test_cli_refuses_bad_grids_without_running(capsys):
    assert main(["rao", "--depth-ratios", "0.03:0.1", "--quiet"]) == 2
    assert "--depth-ratios" in capsys.readouterr().err
    assert main(["rao", "--depth-ratios", "0.03,0.06", "--depth-ratio", "0.06", "--quiet"]) == 2
    assert "not allowed with" in capsys.readouterr().err  # argparse: alternatives


def _rows():
    regimes = ["standing wave", "bore", "breaking"]
    rows = []
    for i, h in enumerate((0.03, 0.06, 0.09)):
        for k, r in enumerate(parse_ratios("0.8:1.8:41")):
            rows.append({"member": f"m{i}-{k}", "status": "completed", "frequency_ratio": r,
                         "depth_ratio": h, "amplitude_ratio": 0.03, "tank_length": 1.0,
                         "regime": regimes[(i + k) % 3],
                         "eta_max_mean_x0.05": h * (1.0 if 0.9 < r < 1.3 else 0.3)})
    rows[5].update(status="failed", regime=None, **{"eta_max_mean_x0.05": None})
    return rows


def test_grid_plots_from_fake_rows(tmp_path):
    rows = _rows()
    assert grid_marker_size(rows) == pytest.approx(200 / 41)
    assert grid_marker_size(rows[:3]) == 8.0
    for png in (plot_rao_grid(rows, tmp_path / "rao.png", model="SWE"),
                plot_occurrence(rows, tmp_path / "occurrence.png", model="SWE",
                                marker_size=grid_marker_size(rows))):
        data = png.read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 20_000
