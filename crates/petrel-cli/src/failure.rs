//! Failures and their exit statuses, and the interrupt that stops a run between files.

use petrel_sim::generate::GenerateError;
use petrel_sim::sweep::SweepError;
use petrel_sim::{ScenarioError, SimError};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A failure and its exit status.
pub(crate) struct Failure {
    pub(crate) status: u8,
    pub(crate) message: String,
}

impl From<ScenarioError> for Failure {
    fn from(e: ScenarioError) -> Self {
        Self {
            status: 2,
            message: e.report(),
        }
    }
}

/// Exit statuses, in one place: 2 for what the user gave (a scenario, a campaign, a spec),
/// 1 for a run that failed, 130 for an interrupt.
impl From<SimError> for Failure {
    fn from(e: SimError) -> Self {
        match e {
            SimError::Interrupted { .. } => Self {
                status: 130,
                message: format!("{e}; nothing written"),
            },
            other => failure(other.to_string()),
        }
    }
}

impl From<SweepError> for Failure {
    fn from(e: SweepError) -> Self {
        let status = match e {
            SweepError::ThreadPool(_) => 1,
            _ => 2,
        };
        Self {
            status,
            message: e.to_string(),
        }
    }
}

impl From<GenerateError> for Failure {
    fn from(e: GenerateError) -> Self {
        Self {
            status: 2,
            message: e.to_string(),
        }
    }
}

pub(crate) fn failure(message: String) -> Failure {
    Failure { status: 1, message }
}

impl Failure {
    /// A mistake in what the user gave (exit status 2).
    pub(crate) fn usage(message: String) -> Self {
        Self { status: 2, message }
    }
}

/// Set by SIGINT/SIGTERM: the run stops at its next progress report, and output stops before
/// the next file, so every file written is complete.
pub(crate) fn interrupt_flag() -> Result<Arc<AtomicBool>, Failure> {
    let flag = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&flag))
            .map_err(|e| failure(format!("cannot handle signals: {e}")))?;
    }
    Ok(flag)
}

/// Fails with status 130 when an interrupt arrived.
pub(crate) fn check_interrupt(flag: &AtomicBool, out: &Path) -> Result<(), Failure> {
    if flag.load(Ordering::Relaxed) {
        Err(Failure {
            status: 130,
            message: format!("interrupted; every file in {} is complete", out.display()),
        })
    } else {
        Ok(())
    }
}
