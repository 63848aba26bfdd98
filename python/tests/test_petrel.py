"""The Python front against the CLI and against itself: the same numbers, the same errors."""

import hashlib
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import petrel

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper.toml"


def cli() -> Path:
    """The release CLI, built if it is not there (``cargo xtask ci`` builds it first)."""
    binary = Path(os.environ.get("PETREL_CLI", ROOT / "target" / "release" / "petrel"))
    if not binary.exists():
        subprocess.run(
            ["cargo", "build", "--release", "--quiet", "-p", "petrel-cli"], cwd=ROOT, check=True
        )
    return binary


@pytest.fixture(scope="module")
def paper_cli(tmp_path_factory):
    """The CLI's run of the paper's study: its summary and its time series."""
    out = tmp_path_factory.mktemp("paper")
    subprocess.run(
        [str(cli()), "run", str(PAPER), "--out", str(out), "--no-figures"],
        check=True,
        capture_output=True,
    )
    summary = json.loads((out / "summary.json").read_text())
    header = (out / "timeseries.csv").read_text().split("\n", 1)[0].split(",")
    table = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    return summary, header, table, (out / "events.csv").read_text()


@pytest.fixture(scope="module")
def paper():
    return petrel.run(petrel.Scenario.load(PAPER))


def test_the_paper_equals_the_clis_run(paper, paper_cli):
    summary, header, table, events = paper_cli
    assert paper.columns == header
    # timeseries.csv prints each number in its shortest round-trip form: parsed, it is the
    # same f64, bit for bit.
    assert paper.table.shape == table.shape
    assert np.array_equal(paper.table, table)
    assert paper.summary == summary
    assert len(paper.events) == events.count("\n") - 1


def test_the_shipped_paper_is_the_file(paper):
    assert petrel.Scenario.paper().toml == PAPER.read_text()
    assert petrel.run(petrel.Scenario.paper()).summary == paper.summary


def test_columns_are_named_arrays(paper):
    t = paper.timeseries["t_s"]
    assert t.dtype == np.float64 and t.shape == (8000,)
    assert t[0] == 0.0 and math.isclose(t[1] - t[0], 0.01)
    assert set(paper.timeseries) == set(paper.columns)
    distances = [c for c in paper.columns if c.startswith("d_")]
    assert distances, paper.columns[:10]
    closest = min(paper.timeseries[c].min() for c in distances)
    assert closest == pytest.approx(paper.summary["min_distance_m"], abs=0)


def test_metrics_only_keeps_the_summary(paper):
    quick = petrel.run(petrel.Scenario.paper(), metrics_only=True)
    assert quick.table.shape == (0, len(quick.columns))
    assert quick.summary == paper.summary


def fingerprint(seed: int) -> str:
    scenario = petrel.Scenario.paper().with_(
        {
            "simulation.duration": 5.0,
            "disturbance": {"kind": "gust", "usv_force_rms": 2.0, "uav_accel_rms": 0.1},
        }
    )
    result = petrel.run(scenario, seed=seed)
    return hashlib.sha256(result.table.tobytes()).hexdigest()


def test_the_same_seed_gives_the_same_arrays_in_a_fresh_process():
    here = fingerprint(7)
    code = (
        "import sys; sys.path.insert(0, %r); from test_petrel import fingerprint; "
        "print(fingerprint(7))" % str(Path(__file__).parent)
    )
    there = subprocess.run(
        [sys.executable, "-c", code], check=True, capture_output=True, text=True
    ).stdout.strip()
    assert here == there
    assert fingerprint(8) != here


def test_stepping_to_the_end_gives_the_runs_results(paper):
    sim = petrel.Simulation(petrel.Scenario.paper())
    assert sim.observe() == {}
    assert not sim.step(100)
    first = sim.observe()
    assert first["t_s"] == pytest.approx(0.99)
    while not sim.step(1000):
        pass
    assert sim.finished and sim.time == pytest.approx(80.0)
    stepped = sim.results()
    assert np.array_equal(stepped.table, paper.table)
    assert stepped.summary == paper.summary
    assert sim.results().summary == paper.summary
    sim.reset()
    assert sim.time == 0.0 and sim.observe() == {}


def test_edits_are_validated_and_named():
    short = petrel.Scenario.paper().with_(simulation__duration=2.0)
    assert short.duration == 2.0
    assert petrel.Scenario.paper().with_({"agents.1.name": "Scout"}).agents[1] == "Scout"
    with pytest.raises(petrel.ScenarioError, match=r"simulation\.duration"):
        petrel.Scenario.paper().with_(simulation__duration=-1.0)
    with pytest.raises(ValueError, match="not an index"):
        petrel.Scenario.paper().with_({"agents.99.name": "Nobody"})


@pytest.mark.parametrize(
    "edit, field",
    [
        ("duration = 80.0", "duration = nan"),
        ("control_rate = 100.0", "control_rate = -100.0"),
        ("[simulation]", "[simulation]\nturbo = true"),
    ],
)
def test_bad_input_raises_the_clis_message(tmp_path, edit, field):
    text = PAPER.read_text()
    assert edit in text
    bad = text.replace(edit, field, 1)
    with pytest.raises(petrel.ScenarioError) as caught:
        petrel.Scenario.from_toml(bad)
    message = str(caught.value)
    assert "line" in message and "column" in message, message
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    out = subprocess.run(
        [str(cli()), "check", str(path)], capture_output=True, text=True
    )
    assert out.returncode == 2
    assert message in out.stderr, (message, out.stderr)
    with pytest.raises(petrel.ScenarioError, match="cannot read"):
        petrel.Scenario.load(tmp_path / "missing.toml")


def test_a_sweep_is_the_clis_and_any_split_merges_into_it(tmp_path):
    scenario = petrel.Scenario.paper().with_(simulation__duration=10.0)
    path = tmp_path / "short.toml"
    path.write_text(scenario.toml)
    args = dict(vary=["controller.gain=1..3"], jitter=0.5, heading_jitter=30.0, seed=3)
    whole = petrel.sweep(scenario, 6, **args)
    out = tmp_path / "campaign"
    subprocess.run(
        [str(cli()), "sweep", str(path), "--runs", "6", "--seed", "3", "--jitter", "0.5",
         "--heading-jitter", "30", "--vary", "controller.gain=1..3", "--out", str(out)],
        check=True,
        capture_output=True,
    )
    assert whole.csv == (out / "runs.csv").read_text()
    assert [r["run"] for r in whole.rows] == list(range(6))
    assert all(1.0 <= r["controller.gain"] <= 3.0 for r in whole.rows)
    parts = [petrel.sweep_runs(scenario, k, 6, **args) for k in ([4, 0, 3], [5, 1], [2])]
    assert petrel.merge(parts).csv == whole.csv
    with pytest.raises(ValueError, match="two parts"):
        petrel.merge([parts[1], parts[1]])
    with pytest.raises(ValueError, match="not in a campaign of 6"):
        petrel.sweep_runs(scenario, [6], 6)
    with pytest.raises(ValueError):
        petrel.sweep(scenario, 2, vary=["controller.gain"])


def test_a_campaign_spread_over_dask_workers_merges_into_one_sweep():
    import distributed  # pinned in python/requirements.txt: the test must not skip
    scenario = petrel.Scenario.paper().with_(simulation__duration=5.0)
    args = dict(vary=["controller.gain=1..3"], seed=11)
    whole = petrel.sweep(scenario, 8, **args)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None,
    ) as cluster, distributed.Client(cluster) as client:
        parts = client.map(
            lambda k: petrel.sweep_runs(scenario, k, 8, threads=1, **args),
            [[0, 2, 4, 6], [1, 3], [5, 7]],
        )
        merged = petrel.merge(client.gather(parts))
    assert merged.csv == whole.csv


def test_a_campaign_spread_over_ray_tasks_merges_into_one_sweep():
    import ray  # pinned in python/requirements.txt: the test must not skip

    scenario = petrel.Scenario.paper().with_(simulation__duration=5.0)
    args = dict(vary=["controller.gain=1..3"], seed=11)
    whole = petrel.sweep(scenario, 8, **args)
    ray.init(
        num_cpus=2, include_dashboard=False, log_to_driver=False, _node_ip_address="127.0.0.1"
    )
    try:
        part = ray.remote(lambda runs: petrel.sweep_runs(scenario, runs, 8, threads=1, **args))
        parts = ray.get([part.remote(k) for k in ([0, 2, 4, 6], [1, 3], [5, 7])])
    finally:
        ray.shutdown()
    assert petrel.merge(parts).csv == whole.csv


def test_check_reports_what_the_cli_prints():
    path = ROOT / "scenarios" / "paper_limited.toml"
    report = petrel.Scenario.load(path).check()
    printed = subprocess.run(
        [str(cli()), "check", str(path)], check=True, capture_output=True, text=True
    ).stdout
    eigenvalues = ", ".join(f"{x:.4f}" for x in report["spectrum"]["eigenvalues"])
    assert f"eigenvalues of L + B (dense): [{eigenvalues}]" in printed
    assert report["theorem4"] == "holds" and "is positive definite" in printed
    assert report["spectrum"]["min"][0] == report["spectrum"]["eigenvalues"][0]
    gains = report["gain_condition"]
    assert gains["verdict"] == "fails"
    assert f"= {gains['lambda_min'][0]:.4f} -> not satisfied" in printed
    observer = report["observer"]
    assert f"<= {observer['bound_per_f_dot']:.4f} x max|dF/dt|" in printed
    assert observer["omega_o_rad_s"] == pytest.approx(40.0)
    safety = report["safety"]
    assert safety["range_ok"] and f"needs more than {safety['needed_range_m']:.2f} m: ok" in printed
    assert (report["agents"], report["uavs"], report["usvs"], report["links"]) == (5, 1, 4, 10)
    assert "safety" not in petrel.Scenario.paper().check()
