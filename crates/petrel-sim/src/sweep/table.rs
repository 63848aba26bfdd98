//! The rows of a campaign: `runs.csv` and the journal a sweep writes as runs finish, both
//! written and read back.

use super::{Drawn, SweepError, Vary};
use std::fmt::Write as _;

/// A column of a real number, named as its field.
macro_rules! number {
    ($field:ident) => {
        Column {
            name: stringify!($field),
            write: |r, s| {
                let _ = write!(s, "{}", r.$field);
            },
            read: |r, f| {
                r.$field = f.parse().map_err(|_| format!("not a number: {f}"))?;
                Ok(())
            },
        }
    };
}

/// A column of a count, named `name`.
macro_rules! count {
    ($name:literal, $field:ident) => {
        Column {
            name: $name,
            write: |r, s| {
                let _ = write!(s, "{}", r.$field);
            },
            read: |r, f| {
                r.$field = f.parse().map_err(|_| format!("not a count: {f}"))?;
                Ok(())
            },
        }
    };
}

/// One run's outcome.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunRow {
    /// Run index in the campaign.
    pub run: usize,
    /// The run's seed.
    pub seed: u64,
    /// How the run ended.
    pub status: RunStatus,
    /// The drawn value of each `vary`, in order.
    pub values: Vec<Drawn>,
    /// Smallest USV hand-point distance (m), NaN when unknown.
    pub min_distance_m: f64,
    /// Number of collision events.
    pub collisions: usize,
    /// First collision (s), NaN when none.
    pub first_collision_s: f64,
    /// Largest tracking error over the last 10 s, over all agents (m).
    pub tracking_error_max_m: f64,
    /// Largest ESO error after the transient, over all agents (m/s²).
    pub eso_error_max_m_s2: f64,
    /// Peak |τ_u| (N).
    pub peak_tau_u_n: f64,
    /// Peak |τ_r| (N·m).
    pub peak_tau_r_nm: f64,
    /// Altitude error over the last 10 s (m).
    pub altitude_error_m: f64,
    /// Encounters the COLREGs assessment judged (`docs/colregs.md`).
    pub encounters: usize,
    /// Those in which the vessel complied.
    pub compliant: usize,
    /// Those with a near miss.
    pub near_misses: usize,
    /// Agents that reached their slots (`summary.json`'s `arrival`).
    pub arrived: usize,
    /// The median arrival (s), NaN unless more than half arrived.
    pub arrival_median_s: f64,
    /// The latest arrival (s), NaN unless all arrived.
    pub arrival_latest_s: f64,
    /// The latest free-motion bound (s), NaN without a speed cap.
    pub free_motion_latest_s: f64,
    /// Agents that stalled short of their slots (`summary.json`'s `arrival`).
    pub stalled_agents: usize,
    /// With the filter, the agents whose observer error broke its bound (assumption 3).
    pub observer_error_agents: usize,
    /// With the filter, the agents whose drift broke its budget (assumption 2).
    pub drift_agents: usize,
    /// Vessel-steps at which the filter's constraints could not all be met.
    pub infeasible_steps: usize,
    /// Why a run failed (commas removed), empty when it did not.
    pub note: String,
}

/// How a run of a campaign ended.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum RunStatus {
    /// It ran to the end.
    #[default]
    Ok,
    /// Its draws made the scenario invalid (e.g. r₂ ≥ r₃).
    Invalid,
    /// It diverged.
    Diverged,
}

impl RunStatus {
    /// The name written in `runs.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Invalid => "invalid",
            Self::Diverged => "diverged",
        }
    }
}

impl std::fmt::Display for RunStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for RunStatus {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        [Self::Ok, Self::Invalid, Self::Diverged]
            .into_iter()
            .find(|r| r.name() == s)
            .ok_or_else(|| format!("unknown run status {s:?}: expected ok, invalid or diverged"))
    }
}

/// Fixed columns of `runs.csv` before the varied parameters.
pub(super) const HEAD: [&str; 3] = ["run", "seed", "status"];

/// A column of `runs.csv` after the varied parameters: its name, how a row writes it and how
/// a field reads back into a row.
struct Column {
    name: &'static str,
    write: fn(&RunRow, &mut String),
    read: fn(&mut RunRow, &str) -> Result<(), String>,
}

/// The columns after the varied parameters, in order: the one list the header, the rows and
/// the parser all follow.
const TAIL: &[Column] = &[
    number!(min_distance_m),
    count!("collisions", collisions),
    number!(first_collision_s),
    number!(tracking_error_max_m),
    number!(eso_error_max_m_s2),
    number!(peak_tau_u_n),
    number!(peak_tau_r_nm),
    number!(altitude_error_m),
    count!("encounters", encounters),
    count!("compliant_encounters", compliant),
    count!("near_misses", near_misses),
    count!("arrived", arrived),
    number!(arrival_median_s),
    number!(arrival_latest_s),
    number!(free_motion_latest_s),
    count!("stalled_agents", stalled_agents),
    count!("observer_error_agents", observer_error_agents),
    count!("drift_agents", drift_agents),
    count!("infeasible_steps", infeasible_steps),
    Column {
        name: "note",
        write: |r, s| s.push_str(&r.note),
        read: |r, f| {
            r.note = f.to_string();
            Ok(())
        },
    },
];

/// The header of `runs.csv` for `vary`.
pub fn header(vary: &[Vary]) -> Vec<String> {
    HEAD.iter()
        .map(ToString::to_string)
        .chain(vary.iter().map(|v| v.path.clone()))
        .chain(TAIL.iter().map(|c| c.name.to_string()))
        .collect()
}

/// `runs.csv`: the header, then one row per run, in run order.
pub fn runs_csv(vary: &[Vary], rows: &[RunRow]) -> String {
    let mut s = header(vary).join(",");
    s.push('\n');
    for r in rows {
        s.push_str(&row_csv(r));
        s.push('\n');
    }
    s
}

/// One row of `runs.csv`, without its newline.
pub(super) fn row_csv(r: &RunRow) -> String {
    let mut s = format!("{},{},{}", r.run, r.seed, r.status);
    for v in &r.values {
        let _ = write!(s, ",{v}");
    }
    for column in TAIL {
        s.push(',');
        (column.write)(r, &mut s);
    }
    s
}

/// Parses `runs.csv` back (for `petrel merge`).
///
/// # Errors
/// A header that does not match `vary`, or a malformed row (its line number).
pub fn parse_runs_csv(text: &str, vary: &[Vary]) -> Result<Vec<RunRow>, SweepError> {
    let mut lines = text.lines();
    let want = header(vary).join(",");
    if lines.next() != Some(want.as_str()) {
        return Err(SweepError::Header);
    }
    lines
        .enumerate()
        .map(|(n, line)| {
            parse_row(line, vary).map_err(|message| SweepError::Row {
                line: n + 2,
                message,
            })
        })
        .collect()
}

/// One row of `runs.csv`.
pub(super) fn parse_row(line: &str, vary: &[Vary]) -> Result<RunRow, String> {
    let f: Vec<&str> = line.split(',').collect();
    let k = vary.len();
    if f.len() != HEAD.len() + k + TAIL.len() {
        return Err("wrong number of fields".into());
    }
    let int = |s: &str| s.parse::<usize>().map_err(|_| format!("not a count: {s}"));
    let t = HEAD.len() + k;
    let mut row = RunRow {
        run: int(f[0])?,
        seed: f[1].parse().map_err(|_| "bad seed".to_string())?,
        status: f[2].parse()?,
        values: vary
            .iter()
            .zip(&f[3..t])
            .map(|(v, s)| {
                v.read(s)
                    .ok_or_else(|| format!("not a value of {}: {s}", v.path))
            })
            .collect::<Result<_, _>>()?,
        ..RunRow::default()
    };
    for (column, field) in TAIL.iter().zip(&f[t..]) {
        (column.read)(&mut row, field)?;
    }
    Ok(row)
}

/// The journal of a campaign under way (`runs.journal`): the `runs.csv` header and a check
/// column, then one line per finished run, in the order the runs finished. Appended and
/// flushed run by run, it is what `petrel sweep --resume` continues from.
pub fn journal_header(vary: &[Vary]) -> String {
    format!("{},check\n", header(vary).join(","))
}

/// A run's journal line: its `runs.csv` row and the row's FNV-1a hash, with the newline.
pub fn journal_line(row: &RunRow) -> String {
    let text = row_csv(row);
    format!("{text},{:016x}\n", fnv1a(text.as_bytes()))
}

/// The runs a journal holds, each once, and how many of its lines were not whole (a line cut
/// by a kill, a corrupted or repeated one), which are left to be run again.
///
/// # Errors
/// A header that does not match `vary`: the journal of another campaign.
pub fn parse_journal(text: &str, vary: &[Vary]) -> Result<(Vec<RunRow>, usize), SweepError> {
    let Some(rest) = text.strip_prefix(&journal_header(vary)) else {
        return Err(SweepError::Header);
    };
    let (mut rows, mut dropped) = (Vec::<RunRow>::new(), 0);
    let mut seen = std::collections::BTreeSet::new();
    // A line counts only with its newline: the last one may have been cut mid-write.
    for line in rest.split_inclusive('\n') {
        let whole = line
            .strip_suffix('\n')
            .and_then(|l| l.rsplit_once(','))
            .filter(|(text, check)| *check == format!("{:016x}", fnv1a(text.as_bytes())))
            .and_then(|(text, _)| parse_row(text, vary).ok())
            .filter(|row| seen.insert(row.run));
        match whole {
            Some(row) => rows.push(row),
            None => dropped += 1,
        }
    }
    Ok((rows, dropped))
}

/// The 64-bit FNV-1a hash: a check that a journal line is the one written.
pub(super) fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// `s` safe as a field of `runs.csv`: commas, quotes and line breaks become spaces.
pub(super) fn csv_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if matches!(c, ',' | '"' | '\n' | '\r') {
                ' '
            } else {
                c
            }
        })
        .collect()
}
