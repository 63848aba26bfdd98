"""Petrel from Python: scenarios, runs as numpy arrays, and simulations stepped one control
step at a time. A thin layer over the Rust crates (``petrel-sim``); ``docs/python.md`` is the
guide.

>>> import petrel
>>> result = petrel.run(petrel.Scenario.paper().with_({"simulation.duration": 1.0}))
>>> len(result.timeseries["t_s"]), result.summary["collision_pairs"]
(100, 0)
"""

from __future__ import annotations

import csv
import io
import json
from typing import Any, Dict, List, Mapping, Optional

import numpy as np

from . import _petrel

__all__ = [
    "Campaign",
    "Results",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "SimulationError",
    "merge",
    "run",
    "sweep",
    "sweep_runs",
]

ScenarioError = _petrel.ScenarioError
"""A scenario that cannot be used; the message is the CLI's, naming each field with its path,
line and column (a ``ValueError``)."""

SimulationError = _petrel.SimulationError
"""A run that failed: a divergence or a controller's failure, with the time and the agent (a
``RuntimeError``)."""


class Scenario:
    """A validated scenario (the TOML file format of ``docs/scenarios.md``)."""

    __slots__ = ("_inner",)

    def __init__(self, inner: Any) -> None:
        self._inner = inner

    @classmethod
    def load(cls, path: Any) -> "Scenario":
        """Reads and validates a scenario file."""
        return cls(_petrel.Scenario.load(str(path)))

    @classmethod
    def paper(cls) -> "Scenario":
        """The paper's Section 4 study: one UAV over four USVs with the improved APF."""
        return cls(_petrel.Scenario.paper())

    @classmethod
    def from_toml(cls, text: str) -> "Scenario":
        """Validates scenario text."""
        return cls(_petrel.Scenario.from_toml(text))

    def with_(self, edits: Optional[Mapping[str, Any]] = None, **fields: Any) -> "Scenario":
        """The scenario with fields set, each by its dotted path: ``with_({"simulation.duration":
        10.0})``, or as keywords with ``__`` for the dots (``simulation__duration=10.0``).
        Arrays of tables are indexed (``"agents.0.limits.tau_u"``); a dict sets a whole table.
        All edits are made, then the scenario is validated once."""
        changes = dict(edits or {})
        changes.update({k.replace("__", "."): v for k, v in fields.items()})
        return Scenario(self._inner.edit(changes))

    def check(self) -> Dict[str, Any]:
        """What ``petrel check`` reports, as a dict: ``spectrum`` (L + B's eigenvalues, or its
        extremes as intervals for a large team), ``theorem4`` (``"holds"``, ``"fails"`` or
        ``"undecided"``), ``gain_condition`` of (43)–(46), ``observer`` (the bound (38) per
        unit of max|dF/dt|) and ``safety`` (the filter's range against the one its team
        needs)."""
        return self._inner.check()

    @property
    def toml(self) -> str:
        """The TOML text."""
        return self._inner.toml

    @property
    def name(self) -> str:
        """The scenario's name."""
        return self._inner.name

    @property
    def duration(self) -> float:
        """Simulated time (s)."""
        return self._inner.duration

    @property
    def dt(self) -> float:
        """The control period (s)."""
        return self._inner.dt

    @property
    def agents(self) -> List[str]:
        """The agents' names, in order."""
        return self._inner.agents

    def __reduce__(self) -> Any:
        # Pickled as its text, so a scenario travels to worker processes (Dask, Ray).
        return (Scenario.from_toml, (self.toml,))

    def __repr__(self) -> str:
        return f"Scenario({self.name!r}, {len(self.agents)} agents, {self.duration} s)"


def _rows(text: str) -> List[Dict[str, str]]:
    return list(csv.DictReader(io.StringIO(text)))


class Results:
    """A run's results: ``timeseries`` (each column of ``timeseries.csv`` as a numpy array),
    ``summary`` (``summary.json`` as a dict), ``events`` and ``encounters`` (the rows of
    ``events.csv`` and ``encounters.csv`` as dicts of strings)."""

    __slots__ = ("timeseries", "summary", "events", "encounters", "table", "columns")

    def __init__(self, raw: Mapping[str, Any]) -> None:
        self.columns: List[str] = list(raw["columns"])
        table = np.frombuffer(raw["table"], dtype="<f8")
        self.table: np.ndarray = table.reshape(int(raw["rows"]), len(self.columns))
        self.timeseries: Dict[str, np.ndarray] = {
            name: self.table[:, k] for k, name in enumerate(self.columns)
        }
        self.summary: Dict[str, Any] = json.loads(raw["summary"])
        self.events: List[Dict[str, str]] = _rows(raw["events"])
        self.encounters: List[Dict[str, str]] = _rows(raw["encounters"])

    def __repr__(self) -> str:
        return f"Results({self.table.shape[0]} samples of {len(self.columns)} columns)"


def _seeded(scenario: Scenario, seed: Optional[int]) -> Scenario:
    return scenario if seed is None else scenario.with_({"simulation.seed": int(seed)})


def run(scenario: Scenario, seed: Optional[int] = None, metrics_only: bool = False) -> Results:
    """Runs ``scenario`` to its end (``seed`` replaces ``simulation.seed``); with
    ``metrics_only`` the time series is left out, as ``petrel run --metrics-only`` does. The
    GIL is released while it runs."""
    return Results(_petrel.run(_seeded(scenario, seed)._inner, metrics_only))


class Simulation:
    """A run stepped from Python with Petrel's own laws: ``step`` advances control steps,
    ``observe`` reads the last sample, ``results`` gives what ``run`` would."""

    def __init__(self, scenario: Scenario, seed: Optional[int] = None) -> None:
        self._scenario = scenario
        self.reset(seed)

    def reset(self, seed: Optional[int] = None) -> Dict[str, float]:
        """Starts again from t = 0 (``seed`` replaces ``simulation.seed``); the first sample
        is taken by the first step, so the observation is empty until then."""
        self._sim = _petrel.Simulation(_seeded(self._scenario, seed)._inner)
        return self.observe()

    def step(self, steps: int = 1) -> bool:
        """Advances ``steps`` control steps, fewer at the end; whether the run is over."""
        return self._sim.step(steps)

    def run(self) -> None:
        """Runs to the end."""
        self._sim.run()

    @property
    def time(self) -> float:
        """Simulated time (s)."""
        return self._sim.time

    @property
    def finished(self) -> bool:
        """Whether the run has reached its duration."""
        return self._sim.finished

    def observe(self) -> Dict[str, float]:
        """The last recorded sample: each column of ``timeseries.csv`` by name."""
        row = np.frombuffer(self._sim.observe(), dtype="<f8")
        return dict(zip(self._sim.columns, row.tolist())) if row.size else {}

    def results(self) -> Results:
        """The results so far, as ``run`` returns them."""
        return Results(self._sim.results())


def _typed(key: str, value: str) -> Any:
    if key in ("run", "seed"):
        return int(value)
    try:
        return float(value)
    except ValueError:
        return value


class Campaign:
    """A campaign's rows as ``petrel sweep`` writes them in ``runs.csv``: ``csv`` is that text,
    ``rows`` its rows as dicts (``run`` and ``seed`` ints, numbers floats, names strings)."""

    __slots__ = ("csv", "rows")

    def __init__(self, text: str) -> None:
        self.csv: str = text
        self.rows: List[Dict[str, Any]] = [
            {k: _typed(k, v) for k, v in row.items()} for row in _rows(text)
        ]

    def __repr__(self) -> str:
        return f"Campaign({len(self.rows)} runs)"


def sweep_runs(
    scenario: Scenario,
    indices: Any,
    runs: int,
    vary: Any = (),
    jitter: float = 0.3,
    heading_jitter: float = 10.0,
    seed: int = 0,
    threads: int = 0,
) -> Campaign:
    """The runs ``indices`` of the campaign of ``runs`` randomised runs of ``scenario`` that
    ``petrel sweep`` would run with the same ``--seed``, ``--vary`` (``"controller.gain=1..3"``,
    ``"avoidance.law=improved,classic"``), ``--jitter`` (m) and ``--heading-jitter`` (degrees),
    in the order given, on ``threads`` threads (0: every core) without the GIL. Parts of one
    campaign, on any machines and split any way, ``merge`` into the rows of one sweep."""
    text = _petrel.sweep(
        scenario._inner, int(runs), [int(r) for r in indices], int(seed), list(vary),
        float(jitter), float(heading_jitter), int(threads),
    )
    return Campaign(text)


def sweep(
    scenario: Scenario,
    runs: int,
    vary: Any = (),
    jitter: float = 0.3,
    heading_jitter: float = 10.0,
    seed: int = 0,
    threads: int = 0,
) -> Campaign:
    """All ``runs`` runs of the campaign: ``petrel sweep``'s ``runs.csv``."""
    return sweep_runs(scenario, range(int(runs)), runs, vary, jitter, heading_jitter, seed, threads)


def merge(parts: Any) -> Campaign:
    """Parts of one campaign (``sweep_runs`` over disjoint index lists) as one, in run order."""
    parts = list(parts)
    if not parts:
        raise ValueError("no parts to merge")
    header = parts[0].csv.split("\n", 1)[0]
    lines = []
    for part in parts:
        head, _, body = part.csv.partition("\n")
        if head != header:
            raise ValueError(f"parts of different campaigns: {head!r} and {header!r}")
        lines.extend(line for line in body.split("\n") if line)
    runs = [int(line.split(",", 1)[0]) for line in lines]
    if len(set(runs)) != len(runs):
        raise ValueError("a run appears in two parts")
    ordered = [line for _, line in sorted(zip(runs, lines))]
    return Campaign("\n".join([header] + ordered) + "\n")
