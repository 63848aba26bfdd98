//! Output files, each written to a temporary name and renamed when complete, and the exports
//! that observe a run beside its recording (`mcap`: the Foxglove replay).

mod mcap;

use crate::failure::{Failure, failure};
use mcap::McapOutput;
use petrel_sim::Scenario;
use petrel_sim::observe::StepObserver;
use std::path::{Path, PathBuf};

/// What `run` writes besides the summary and the events.
pub(crate) struct Outputs {
    pub(crate) figures: bool,
    /// No time series (and so no figures).
    pub(crate) metrics_only: bool,
    /// An MCAP file and its frame rate (Hz).
    pub(crate) mcap: Option<(PathBuf, f64)>,
}

/// An output written as the run goes: a step observer that the run finishes, then
/// completes into its file. A new format is a module implementing this and a line in
/// [`exports`].
pub(crate) trait Export: StepObserver + Send {
    /// Makes the finished output a complete file under its final name, and says so.
    fn complete(self: Box<Self>) -> Result<(), Failure>;

    /// Removes what a run that failed left of it.
    fn abandon(self: Box<Self>);
}

/// The exports `outputs` asks for, each started, in the order they observe the run.
pub(crate) fn exports(
    outputs: &Outputs,
    scenario: &Scenario,
) -> Result<Vec<Box<dyn Export>>, Failure> {
    let mut all: Vec<Box<dyn Export>> = Vec::new();
    if let Some((path, rate)) = &outputs.mcap {
        all.push(Box::new(McapOutput::start(path, scenario, *rate)?));
    }
    Ok(all)
}

/// Writes through a temporary file in the same directory, renamed when complete, so a reader
/// never sees a half-written file.
pub(crate) fn write_atomic(
    path: &Path,
    body: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), Failure> {
    let tmp = path.with_extension("partial");
    let io = |e: std::io::Error| failure(format!("cannot write {}: {e}", path.display()));
    let file = std::fs::File::create(&tmp).map_err(io)?;
    phase!("writing {}", path.display());
    let mut w = std::io::BufWriter::new(file);
    body(&mut w).map_err(io)?;
    w.into_inner()
        .map_err(|e| io(e.into_error()))?
        .sync_all()
        .map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}
