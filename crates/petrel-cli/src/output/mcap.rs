//! The Foxglove replay (`--mcap FILE`): `petrel_sim::foxglove::McapExport` into the file's
//! temporary name, renamed when the run has closed it.

use super::Export;
use crate::failure::{Failure, failure};
use petrel_sim::Scenario;
use petrel_sim::foxglove::{ExportError, McapExport};
use petrel_sim::observe::{Observed, StepContext, StepObserver};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// The MCAP file being written, and where it goes when complete.
pub(crate) struct McapOutput {
    export: McapExport<BufWriter<File>>,
    path: PathBuf,
}

impl McapOutput {
    /// The exporter of `scenario`'s run at `rate` frames a second, writing to `path`'s
    /// temporary file.
    pub(crate) fn start(path: &Path, scenario: &Scenario, rate: f64) -> Result<Self, Failure> {
        let io = |e: std::io::Error| failure(format!("cannot write {}: {e}", path.display()));
        let partial = path.with_extension("partial");
        let file = File::create(&partial).map_err(io)?;
        let export = McapExport::new(BufWriter::new(file), scenario, rate).map_err(|e| {
            let _ = std::fs::remove_file(&partial);
            match e {
                ExportError::Rate(_) => Failure::usage(format!("--mcap-rate: {e}")),
                ExportError::Mcap(_) => failure(format!("{}: {e}", path.display())),
            }
        })?;
        Ok(Self {
            export,
            path: path.to_path_buf(),
        })
    }
}

impl StepObserver for McapOutput {
    fn observe(&mut self, step: &StepContext<'_>) -> Observed {
        self.export.observe(step)
    }

    fn finish(&mut self) -> Observed {
        self.export.finish()
    }
}

impl Export for McapOutput {
    fn complete(self: Box<Self>) -> Result<(), Failure> {
        let path = &self.path;
        let io = |e: String| failure(format!("cannot write {}: {e}", path.display()));
        phase!("writing {}", path.display());
        let (summary, w) = self.export.into_parts();
        w.into_inner()
            .map_err(|e| io(e.into_error().to_string()))?
            .sync_all()
            .map_err(|e| io(e.to_string()))?;
        std::fs::rename(path.with_extension("partial"), path).map_err(|e| io(e.to_string()))?;
        say!(
            "  wrote {} ({} frames, {} messages)",
            path.display(),
            summary.frames,
            summary.messages
        );
        Ok(())
    }

    fn abandon(self: Box<Self>) {
        let partial = self.path.with_extension("partial");
        drop(self);
        let _ = std::fs::remove_file(partial);
    }
}
