# SPDX-License-Identifier: Apache-2.0
"""``wbc.app.plots`` turns a run directory into PNG figures, as far as the run's log supports."""

import json

import numpy as np
import pytest
from PIL import Image

from wbc.app.plots import write_plots
from wbc.app.runner import run_scenario
from wbc.app.scenario import apply_overrides, load_scenario
from wbc.errors import ConfigError

ROBOT_FIGURES = {"balance.png", "moment_split.png", "footprints.png"}


def _run(name: str, out_dir, overrides=()):
    run_scenario(apply_overrides(load_scenario(name), list(overrides)), out_dir=out_dir)
    return out_dir


def assert_readable_pngs(paths, names):
    """``paths`` are exactly the files ``names``, each a PNG of some size that is not blank."""
    assert sorted(p.name for p in paths) == sorted(names)
    for path in paths:
        assert path.is_file() and path.stat().st_size > 0
        with Image.open(path) as image:
            assert image.format == "PNG"
            assert image.width > 400 and image.height > 300
            pixels = np.asarray(image.convert("L"), dtype=float)
        assert pixels.std() > 0.0, f"{path.name} is blank"


@pytest.fixture(scope="module")
def pushed_walk(tmp_path_factory):
    """A short walk in place with a push in it: a touchdown at ~1.0 s, the push at 0.8 s."""
    return _run("push-in-place", tmp_path_factory.mktemp("pip"),
                ["duration_s=1.2", "push.start_s=0.8"])


def test_balance_run_writes_its_three_figures_into_the_run_directory(pushed_walk):
    paths = write_plots(pushed_walk)
    assert all(p.parent == pushed_walk for p in paths)
    assert_readable_pngs(paths, ROBOT_FIGURES)


def test_titles_name_the_scenario_and_its_parameters(pushed_walk):
    from wbc.app.log import load_log
    from wbc.app.plots import balance_figure

    log, _ = load_log(pushed_walk / "log.npz")
    summary = json.loads((pushed_walk / "summary.json").read_text())
    title = balance_figure(log, summary).get_suptitle()
    for text in ("push-in-place", "push 100 N", "step 0.5 s", "speed 0 km/h"):
        assert text in title


def test_joint_pd_run_writes_what_its_log_supports_into_out_dir(tmp_path):
    """No moment split in a joint-PD log: no moment_split.png, and no crash; the figures go to
    ``out_dir`` (created) when it is given."""
    run = _run("pd-stand", tmp_path / "pd", ["duration_s=0.3"])
    out = tmp_path / "figures" / "pd"
    paths = write_plots(run, out)
    assert {p.parent for p in paths} == {out}
    assert_readable_pngs(paths, {"balance.png", "footprints.png"})
    assert not list(run.glob("*.png"))


def test_jumping_pendulum_run_writes_fig_16(tmp_path):
    run = _run("jumping-pendulum", tmp_path / "jump")
    assert_readable_pngs(write_plots(run), {"jumping_pendulum.png"})


def test_missing_run_directory_is_a_config_error_naming_it(tmp_path):
    missing = tmp_path / "no-such-run"
    with pytest.raises(ConfigError, match=str(missing)):
        write_plots(missing)


def test_missing_summary_is_a_config_error_naming_it(tmp_path):
    np.savez(tmp_path / "log.npz", time_s=np.arange(3.0))
    with pytest.raises(ConfigError, match=str(tmp_path / "summary.json")):
        write_plots(tmp_path)


def test_log_without_the_needed_keys_is_a_config_error_naming_it(tmp_path):
    (tmp_path / "summary.json").write_text(json.dumps({"scenario": "x", "params": {}}))
    np.savez(tmp_path / "log.npz", time_s=np.arange(3.0))
    with pytest.raises(ConfigError, match="inclination_deg") as info:
        write_plots(tmp_path)
    assert str(tmp_path / "log.npz") in str(info.value)


def test_a_campaign_directory_gets_its_capability_map(tmp_path):
    """A campaign of hand-made rows: the map's cells hold the fraction of their runs
    recovered, and a directory without runs is refused naming it."""
    import csv
    import json

    from wbc.app.campaign import COLUMNS
    from wbc.app.campaign_plot import capability_map_figure, load_campaign

    out = tmp_path / "camp"
    out.mkdir()
    (out / "campaign.json").write_text(json.dumps(
        {"scenario": "stand-push", "robot": "biped130", "set": [], "seed": 0, "vary": []}))
    with pytest.raises(ConfigError, match="no finished runs"):
        load_campaign(out)
    rows = []
    for i, (force, direction, ok) in enumerate([(50, 10, True), (55, 12, False),
                                                (300, 100, False), (20, 200, True)]):
        row = dict.fromkeys(COLUMNS, "")
        row.update(sample=i, force_n=force, direction_deg=direction, bound0_n=200,
                   bound1_n=350, recovered=ok, fell=not ok)
        rows.append(row)
    with (out / "runs.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    meta, loaded = load_campaign(out)
    fig = capability_map_figure(meta, loaded)
    cells = fig.axes[0].collections[0].get_array()
    values = sorted(float(v) for v in cells.compressed())
    assert values == [0.0, 0.5, 1.0]  # (50 N, 55 N) share a cell: one of two recovered
    assert [p.name for p in write_plots(out)] == ["capability_map.png"]
    with pytest.raises(ConfigError, match="not a campaign directory"):
        load_campaign(tmp_path)
