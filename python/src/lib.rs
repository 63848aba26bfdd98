//! `petrel._petrel`: the extension module under the `petrel` Python package, a thin layer over
//! `petrel-sim`'s public API. The package (`python/petrel/__init__.py`) turns what it returns
//! into numpy arrays and dicts; `docs/python.md` is the user's guide.

use petrel_consensus::spectral::{Strategy, Verdict};
use petrel_observer::EsoBound;
use petrel_sim::laws::Safety;
use petrel_sim::record::Detail;
use petrel_sim::runner::Run;
use petrel_sim::scenario::AgentConfig;
use petrel_sim::sweep::{SweepSpec, Vary, runs_csv, shard_runs, sweep_runs};
use petrel_sim::{Recording, Scenario, SimError, Simulation, StepObserver, Summary};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString};

pyo3::create_exception!(
    petrel,
    ScenarioError,
    PyValueError,
    "A scenario that cannot be used: its message is the CLI's, with each field's path, line \
     and column."
);
pyo3::create_exception!(
    petrel,
    SimulationError,
    PyRuntimeError,
    "A run that failed: a divergence or a controller's failure, with the time and the agent."
);

fn scenario_error(e: &petrel_sim::ScenarioError) -> PyErr {
    ScenarioError::new_err(e.report())
}

fn simulation_error(e: &SimError) -> PyErr {
    SimulationError::new_err(e.to_string())
}

/// A validated scenario and the TOML text it was read from.
#[pyclass(name = "Scenario", module = "petrel._petrel", frozen)]
struct PyScenario {
    text: String,
    inner: Scenario,
}

impl PyScenario {
    fn parse(text: String) -> PyResult<Self> {
        let inner = Scenario::parse(&text).map_err(|e| scenario_error(&e))?;
        Ok(Self { text, inner })
    }
}

/// The TOML value of a Python bool, int, float or str, or of a list or dict of them.
fn toml_value(value: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if value.is_instance_of::<PyBool>() {
        Ok(toml::Value::Boolean(value.extract()?))
    } else if value.is_instance_of::<PyInt>() {
        Ok(toml::Value::Integer(value.extract()?))
    } else if value.is_instance_of::<PyFloat>() {
        Ok(toml::Value::Float(value.extract()?))
    } else if value.is_instance_of::<PyString>() {
        Ok(toml::Value::String(value.extract()?))
    } else if let Ok(list) = value.cast::<PyList>() {
        list.iter()
            .map(|v| toml_value(&v))
            .collect::<PyResult<_>>()
            .map(toml::Value::Array)
    } else if let Ok(dict) = value.cast::<PyDict>() {
        dict.iter()
            .map(|(k, v)| Ok((k.extract::<String>()?, toml_value(&v)?)))
            .collect::<PyResult<_>>()
            .map(toml::Value::Table)
    } else {
        Err(PyValueError::new_err(format!(
            "a scenario value must be a bool, int, float, str, list or dict, got {}",
            value.get_type().name()?
        )))
    }
}

/// `node` with the value at the path `keys` below it set to `value`: tables by key (a missing
/// table on the way is made), arrays (such as `agents`) by index.
fn set_at(node: &mut toml::Value, keys: &[&str], value: toml::Value) -> Result<(), String> {
    let Some((key, rest)) = keys.split_first() else {
        *node = value;
        return Ok(());
    };
    match node {
        toml::Value::Table(table) => {
            let child = table
                .entry((*key).to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            set_at(child, rest, value)
        }
        toml::Value::Array(items) => {
            let len = items.len();
            let item = (key.parse::<usize>().ok())
                .and_then(|k| items.get_mut(k))
                .ok_or_else(|| format!("{key:?} is not an index of the {len} items"))?;
            set_at(item, rest, value)
        }
        _ => Err(format!("{key:?} is below a value, not a table or an array")),
    }
}

#[pymethods]
impl PyScenario {
    /// Reads and validates a scenario file.
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            scenario_error(&petrel_sim::ScenarioError::Io {
                path: path.display().to_string(),
                message: e.to_string(),
            })
        })?;
        Self::parse(text)
    }

    /// The paper's Section 4 study (`scenarios/paper.toml`).
    #[staticmethod]
    fn paper() -> Self {
        Self {
            text: Scenario::PAPER_TOML.to_string(),
            inner: Scenario::paper(),
        }
    }

    /// Validates scenario text.
    #[staticmethod]
    fn from_toml(text: String) -> PyResult<Self> {
        Self::parse(text)
    }

    /// The scenario with each field of `edits` (dotted path to value: `simulation.duration`,
    /// `agents.0.limits.tau_u`) set, then validated once.
    fn edit(&self, edits: &Bound<'_, PyDict>) -> PyResult<Self> {
        let table: toml::Table = toml::from_str(&self.text)
            .map_err(|e| PyValueError::new_err(format!("the scenario's own text: {e}")))?;
        let mut root = toml::Value::Table(table);
        for (path, value) in edits.iter() {
            let path: String = path.extract()?;
            let keys: Vec<&str> = path.split('.').collect();
            set_at(&mut root, &keys, toml_value(&value)?)
                .map_err(|e| PyValueError::new_err(format!("{path}: {e}")))?;
        }
        let text =
            toml::to_string(&root).map_err(|e| PyValueError::new_err(format!("edits: {e}")))?;
        Self::parse(text)
    }

    /// What `petrel check` reports, as a dict: the spectrum of L + B and Theorem 4, the gain
    /// condition of (43)–(46), the observer's bound (38) and the safety filter's range
    /// against the range its team needs (`docs/python.md`).
    fn check<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.inner;
        let out = PyDict::new(py);
        let uavs = s.agents().iter().filter(|a| a.is_uav()).count();
        out.set_item("agents", s.agents().len())?;
        out.set_item("uavs", uavs)?;
        out.set_item("usvs", s.agents().len() - uavs)?;
        let g = s.graph();
        out.set_item("graph", format!("{:?}", g.kind()).to_lowercase())?;
        out.set_item("links", g.link_count())?;
        let k: Vec<f64> = s.agents().iter().map(AgentConfig::gain).collect();
        let zeta: Vec<f64> = k.iter().map(|k| k / 4.0).collect();
        let analysis = g
            .analyse(Strategy::Auto, Some((&k, &zeta)))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let e = &analysis.extremes;
        let spectrum = PyDict::new(py);
        spectrum.set_item("method", format!("{:?}", e.method).to_lowercase())?;
        spectrum.set_item("count", e.count)?;
        spectrum.set_item("min", (e.min.lower, e.min.upper))?;
        spectrum.set_item("max", (e.max.lower, e.max.upper))?;
        spectrum.set_item("eigenvalues", e.all.clone())?;
        out.set_item("spectrum", spectrum)?;
        out.set_item("theorem4", verdict(analysis.theorem4))?;
        if let Some(c) = &analysis.gains {
            let gains = PyDict::new(py);
            gains.set_item("lambda_min", (c.lambda_min.lower, c.lambda_min.upper))?;
            gains.set_item("verdict", verdict(c.verdict))?;
            gains.set_item("decay_rate", c.decay_rate)?;
            out.set_item("gain_condition", gains)?;
        }
        if let Some(p) = s.eso_params() {
            let b = EsoBound::new(&p, &nalgebra::Matrix3::identity())
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            let observer = PyDict::new(py);
            observer.set_item("epsilon_s", p.epsilon)?;
            observer.set_item("omega_o_rad_s", 1.0 / p.epsilon)?;
            observer.set_item("bound_per_f_dot", b.ultimate(1.0))?;
            observer.set_item("paper_radius_per_f_dot", b.radius_38(1.0))?;
            out.set_item("observer", observer)?;
        }
        if let Safety::Cbf(f) = s.safety() {
            let (range, needed) = (f.params().range, f.needed_range(s.agents().len()));
            let safety = PyDict::new(py);
            safety.set_item("range_m", range)?;
            safety.set_item("needed_range_m", needed)?;
            safety.set_item("range_ok", range > needed)?;
            out.set_item("safety", safety)?;
        }
        Ok(out)
    }

    /// The TOML text.
    #[getter]
    fn toml(&self) -> &str {
        &self.text
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    /// Simulated time (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// The control period (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }

    /// The agents' names, in order.
    #[getter]
    fn agents(&self) -> Vec<String> {
        (self.inner.agents().iter())
            .map(|a| a.name().to_string())
            .collect()
    }
}

/// A verdict's name: `holds`, `fails` or `undecided`.
fn verdict(v: Verdict) -> &'static str {
    match v {
        Verdict::Holds => "holds",
        Verdict::Fails => "fails",
        Verdict::Undecided => "undecided",
    }
}

/// What a finished recording hands to Python: the time series as little-endian f64 bytes with
/// its columns, and the summary, events and encounters as the CLI writes them.
fn results<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    rec: &Recording,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("columns", rec.header())?;
    out.set_item("rows", rec.len())?;
    let table: Vec<u8> = rec.table().iter().flat_map(|v| v.to_le_bytes()).collect();
    out.set_item("table", PyBytes::new(py, &table))?;
    let summary = Summary::of(
        rec,
        scenario.name(),
        scenario.avoidance_law().name(),
        scenario.duration(),
    );
    let json = serde_json::to_string(&summary)
        .map_err(|e| PyRuntimeError::new_err(format!("summary: {e}")))?;
    out.set_item("summary", json)?;
    let mut events = Vec::new();
    rec.write_events_csv(&mut events)?;
    out.set_item("events", String::from_utf8_lossy(&events))?;
    let mut encounters = Vec::new();
    rec.write_encounters_csv(&mut encounters)?;
    out.set_item("encounters", String::from_utf8_lossy(&encounters))?;
    Ok(out)
}

/// Runs `scenario` to its end without the GIL and returns its results (see [`results`]);
/// `metrics_only` keeps the summary and events but not the time series.
#[pyfunction]
#[pyo3(signature = (scenario, metrics_only = false))]
fn run<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    metrics_only: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let detail = if metrics_only {
        Detail::Metrics
    } else {
        Detail::Full
    };
    let inner = &scenario.inner;
    let rec = py
        .detach(|| Simulation::new(inner).record(detail))
        .map_err(|e| simulation_error(&e))?;
    results(py, inner, &rec)
}

/// The rows of `runs.csv`, as `petrel sweep` writes it, of the campaign's runs `indices` (all
/// `runs` of it when `None`), run without the GIL on `threads` threads (0: every core). A
/// campaign split over any lists of indices gives the rows of one sweep.
#[pyfunction]
#[pyo3(signature = (scenario, runs, indices = None, seed = 0, vary = Vec::new(), jitter = 0.3, heading_jitter = 10.0, threads = 0))]
#[allow(clippy::too_many_arguments)]
fn sweep(
    py: Python<'_>,
    scenario: &PyScenario,
    runs: usize,
    indices: Option<Vec<usize>>,
    seed: u64,
    vary: Vec<String>,
    jitter: f64,
    heading_jitter: f64,
    threads: usize,
) -> PyResult<String> {
    let vary = (vary.iter())
        .map(|v| v.parse().map_err(|e: String| PyValueError::new_err(e)))
        .collect::<PyResult<Vec<Vary>>>()?;
    let spec = SweepSpec {
        runs,
        seed,
        vary,
        jitter,
        heading_jitter_deg: heading_jitter,
    };
    let indices = indices.unwrap_or_else(|| shard_runs(&spec, None));
    if let Some(&r) = indices.iter().find(|&&r| r >= runs) {
        return Err(PyValueError::new_err(format!(
            "run {r} is not in a campaign of {runs} runs"
        )));
    }
    let text = &scenario.text;
    let rows = py
        .detach(|| sweep_runs(text, &spec, &indices, threads, &|_| ()))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(runs_csv(&spec.vary, &rows))
}

/// A simulation stepped from Python: Petrel's own laws, one control step at a time.
#[pyclass(name = "Simulation", module = "petrel._petrel", unsendable)]
struct PySimulation {
    scenario: Scenario,
    sim: Simulation,
    rec: Recording,
    /// Whether the recording has been finished (its open episodes closed).
    closed: bool,
}

#[pymethods]
impl PySimulation {
    #[new]
    fn new(scenario: &PyScenario) -> Self {
        let scenario = scenario.inner.clone();
        Self {
            sim: Simulation::new(&scenario),
            rec: Recording::new(&scenario, Detail::Full),
            scenario,
            closed: false,
        }
    }

    /// Advances `steps` control steps (fewer at the end of the run) without the GIL; whether
    /// the run is over.
    #[pyo3(signature = (steps = 1))]
    fn step(&mut self, py: Python<'_>, steps: usize) -> PyResult<bool> {
        let Self { sim, rec, .. } = self;
        py.detach(|| {
            for _ in 0..steps {
                if sim.finished() {
                    break;
                }
                sim.step(rec)?;
            }
            Ok::<_, SimError>(())
        })
        .map_err(|e| simulation_error(&e))?;
        Ok(self.sim.finished())
    }

    /// Runs to the end without the GIL.
    fn run(&mut self, py: Python<'_>) -> PyResult<()> {
        let Self { sim, rec, .. } = self;
        py.detach(|| sim.run(Run::new().observer(rec)))
            .map_err(|e| simulation_error(&e))?;
        self.closed = true;
        Ok(())
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time()
    }

    /// Whether the run has reached its duration.
    #[getter]
    fn finished(&self) -> bool {
        self.sim.finished()
    }

    /// The time-series columns of [`Self::observe`].
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.rec.header()
    }

    /// The last recorded sample, as little-endian f64 bytes in the order of `columns`; empty
    /// before the first step.
    fn observe<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let mut row = Vec::new();
        if let Some(k) = self.rec.len().checked_sub(1) {
            self.rec.row(k, &mut row);
        }
        let bytes: Vec<u8> = row.iter().flat_map(|v| v.to_le_bytes()).collect();
        PyBytes::new(py, &bytes)
    }

    /// The results of the run so far, as `run` returns them; at the end of the run the
    /// recording is finished first (its open episodes closed), as `run` does.
    fn results<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        if self.sim.finished() && !self.closed {
            self.rec
                .finish()
                .map_err(|e| SimulationError::new_err(format!("finishing the recording: {e}")))?;
            self.closed = true;
        }
        results(py, &self.scenario, &self.rec)
    }
}

/// The extension module.
#[pymodule]
fn _petrel(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScenario>()?;
    m.add_class::<PySimulation>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    Ok(())
}
