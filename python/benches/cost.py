"""The Python front's cost, as a table: ``python3 python/benches/cost.py`` (after ``pip install
./python`` and ``cargo build --release -p petrel-cli``). Medians of repeated runs of the
paper's study; docs/performance.md keeps the figures."""

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import petrel

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper.toml"
CLI = ROOT / "target" / "release" / "petrel"


def median_s(f, repeats=7):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def cli(*args):
    subprocess.run([str(CLI), "run", str(PAPER), *args], check=True, capture_output=True)


def per_step(sim, observe):
    sim.reset()
    sim.step(10)
    steps = 0
    start = time.perf_counter()
    while not sim.step():
        if observe:
            sim.observe()
        steps += 1
    return (time.perf_counter() - start) / steps


def main():
    if not CLI.exists():
        sys.exit(f"{CLI} is missing: cargo build --release -p petrel-cli")
    paper = petrel.Scenario.load(PAPER)
    out = tempfile.mkdtemp()
    rows = [
        ("petrel.run(paper)", median_s(lambda: petrel.run(paper))),
        ("petrel run paper.toml --no-figures", median_s(lambda: cli("--out", out, "--no-figures"))),
        ("petrel.run(paper, metrics_only=True)", median_s(lambda: petrel.run(paper, metrics_only=True))),
        ("petrel run paper.toml --metrics-only", median_s(lambda: cli("--out", out, "--metrics-only"))),
    ]
    sim = petrel.Simulation(paper)
    steps = [
        (name, statistics.median(per_step(sim, observe) for _ in range(3)))
        for name, observe in [("Simulation.step()", False), ("Simulation.step() + observe()", True)]
    ]
    print("| what | median |")
    print("|---|---|")
    for name, seconds in rows:
        print(f"| {name} | {seconds * 1e3:.1f} ms |")
    for name, seconds in steps:
        print(f"| {name}, per control step | {seconds * 1e6:.1f} µs |")


if __name__ == "__main__":
    main()
