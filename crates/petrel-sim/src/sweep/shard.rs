//! Shards: a campaign split over machines, by hand (`I/N`) or from the job scheduler.

/// Which runs this process computes: run r belongs to shard r mod count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard (0-based).
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// `I/N` with 0 ≤ I < N.
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("a shard is I/N with 0 <= I < N, got {s:?}");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) =
            (i.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

/// Where a shard comes from: given as `I/N`, or `auto`, read from the job scheduler's
/// environment ([`Shard::from_scheduler`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardSpec {
    /// This shard.
    Given(Shard),
    /// The scheduler's task index and count.
    Auto,
}

impl std::str::FromStr for ShardSpec {
    type Err = String;

    /// `auto`, or `I/N` with 0 ≤ I < N.
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "auto" {
            return Ok(Self::Auto);
        }
        s.parse()
            .map(Self::Given)
            .map_err(|e| format!("{e}, or auto"))
    }
}

/// Kubernetes gives an Indexed Job's pods their index but not the completion count: the
/// manifest sets it in this variable (or `--shard-count` gives it).
pub const SHARD_COUNT_VARIABLE: &str = "PETREL_SHARD_COUNT";

/// Why the scheduler's environment gave no shard.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// Neither scheduler's variables are set.
    #[error(
        "--shard auto found no job scheduler: it reads SLURM_ARRAY_TASK_ID (a Slurm job \
         array) or JOB_COMPLETION_INDEX (a Kubernetes Indexed Job), and neither is set"
    )]
    NoScheduler,
    /// A variable that is not a count or an index.
    #[error("{name} = {value:?} is not a whole number")]
    NotANumber {
        /// The variable.
        name: &'static str,
        /// Its value.
        value: String,
    },
    /// A Slurm array whose size is unknown.
    #[error(
        "SLURM_ARRAY_TASK_ID is set but the array's size is not: it reads \
         SLURM_ARRAY_TASK_COUNT, or SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_MAX"
    )]
    NoSlurmCount,
    /// A Kubernetes index without a count.
    #[error(
        "JOB_COMPLETION_INDEX is set but not the number of shards: give --shard-count N or \
         set {SHARD_COUNT_VARIABLE} (the Job's completions)"
    )]
    NoIndexedCount,
    /// A task the shards cannot number: outside the array, or off its step.
    #[error("{source_} gives task {task}, which is not one of {count} shards: {why}")]
    NotAShard {
        /// Which scheduler.
        source_: &'static str,
        /// The task's index as the scheduler gave it.
        task: usize,
        /// The number of shards.
        count: usize,
        /// What is wrong.
        why: String,
    },
    /// `--shard-count` disagrees with the scheduler's own count.
    #[error("--shard-count {given} but the Slurm array has {array} tasks")]
    CountMismatch {
        /// The flag's count.
        given: usize,
        /// The array's.
        array: usize,
    },
}

impl Shard {
    /// The shard of this task of a job array, from the scheduler's variables (`var` reads
    /// one; `count` is `--shard-count`):
    /// - Slurm: `SLURM_ARRAY_TASK_ID`, numbered from `SLURM_ARRAY_TASK_MIN` (default 0) in
    ///   steps of `SLURM_ARRAY_TASK_STEP` (default 1), of `SLURM_ARRAY_TASK_COUNT` tasks, or
    ///   (MAX − MIN)/STEP + 1 without it;
    /// - Kubernetes Indexed Jobs: `JOB_COMPLETION_INDEX`, of `count` or
    ///   [`SHARD_COUNT_VARIABLE`] shards.
    ///
    /// # Errors
    /// No scheduler's variables, a value that is no number, a count missing, or a task
    /// that is not one of the shards, each naming the variables.
    pub fn from_scheduler(
        var: impl Fn(&str) -> Option<String>,
        count: Option<usize>,
    ) -> Result<Self, ShardError> {
        let number = |name: &'static str| -> Result<Option<usize>, ShardError> {
            var(name)
                .map(|v| {
                    v.trim().parse().map_err(|_| ShardError::NotANumber {
                        name,
                        value: v.clone(),
                    })
                })
                .transpose()
        };
        let shard = |source_, task: usize, index: Option<usize>, count: usize| match index {
            Some(index) if index < count => Ok(Self { index, count }),
            _ => Err(ShardError::NotAShard {
                source_,
                task,
                count,
                why: if count == 0 {
                    "there are no shards".into()
                } else {
                    "number the array's tasks 0 to N − 1 (or MIN to MAX in one step)".into()
                },
            }),
        };
        if let Some(task) = number("SLURM_ARRAY_TASK_ID")? {
            let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
            let array = match (
                number("SLURM_ARRAY_TASK_COUNT")?,
                number("SLURM_ARRAY_TASK_MAX")?,
            ) {
                (Some(n), _) => n,
                (None, Some(max)) if max >= min => (max - min) / step + 1,
                _ => return Err(ShardError::NoSlurmCount),
            };
            if let Some(given) = count.filter(|&c| c != array) {
                return Err(ShardError::CountMismatch { given, array });
            }
            let index = task
                .checked_sub(min)
                .filter(|off| off % step == 0)
                .map(|off| off / step);
            return shard("Slurm", task, index, array);
        }
        if let Some(task) = number("JOB_COMPLETION_INDEX")? {
            let count = match count {
                Some(c) => c,
                None => number(SHARD_COUNT_VARIABLE)?.ok_or(ShardError::NoIndexedCount)?,
            };
            return shard("Kubernetes", task, Some(task), count);
        }
        Err(ShardError::NoScheduler)
    }
}
