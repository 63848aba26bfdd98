//! The journal of a campaign under way (`runs.journal`): every line a run's `runs.csv` row and
//! its check, read back exactly; a line a kill cut, a corrupted one and a repeated one are
//! dropped and counted, so that `petrel sweep --resume` runs them again.

use petrel_sim::Scenario;
use petrel_sim::sweep::{self, SweepSpec};

fn campaign() -> (String, SweepSpec) {
    let text = Scenario::PAPER_TOML.replacen("duration = 80.0", "duration = 1.0", 1);
    let spec = SweepSpec {
        runs: 6,
        seed: 3,
        vary: vec!["controller.gain=1.5..2.5".parse().unwrap()],
        jitter: 0.3,
        heading_jitter_deg: 10.0,
    };
    (text, spec)
}

#[test]
fn a_journal_reads_back_its_rows_and_drops_what_is_not_whole() {
    let (text, spec) = campaign();
    let rows = sweep::sweep(&text, &spec, None, 1, &|_, _| {}).unwrap();
    let mut journal = sweep::journal_header(&spec.vary);
    // In the order the runs finished, not run order.
    for r in rows.iter().rev() {
        journal.push_str(&sweep::journal_line(r));
    }
    let (mut back, dropped) = sweep::parse_journal(&journal, &spec.vary).unwrap();
    back.sort_by_key(|r| r.run);
    assert_eq!(dropped, 0);
    assert_eq!(
        sweep::runs_csv(&spec.vary, &back),
        sweep::runs_csv(&spec.vary, &rows),
        "the rows round-trip exactly"
    );
    // Run 5's line repeated, run 2's with one digit changed, run 0's cut (the last line).
    let lines: Vec<&str> = journal.split_inclusive('\n').collect();
    let corrupted = lines[4].replacen('2', "3", 1);
    let last = lines[6];
    let damaged = [
        lines[0],
        lines[1],
        lines[1],
        lines[2],
        lines[3],
        &corrupted,
        lines[5],
        &last[..last.len() - 5],
    ]
    .concat();
    let (back, dropped) = sweep::parse_journal(&damaged, &spec.vary).unwrap();
    assert_eq!(dropped, 3, "a repeat, a corruption and a cut");
    let runs: Vec<usize> = back.iter().map(|r| r.run).collect();
    assert_eq!(runs, [5, 4, 3, 1]);
    let other = sweep::journal_header(&[]) + &sweep::journal_line(&rows[0]);
    assert!(
        sweep::parse_journal(&other, &spec.vary).is_err(),
        "another campaign's journal"
    );
}
