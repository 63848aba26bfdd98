//! Formations that change shape: offsets on a schedule (column to line and back) and offsets
//! at a velocity (vessels each on a path of their own), under actuator limits with the APF
//! and the safety filter.

use petrel_sim::record::Detail;
use petrel_sim::{Scenario, Simulation, Summary};
use std::fmt::Write as _;

/// Four USVs (|τ_u| ≤ 30 N, |τ_r| ≤ 10 N·m) behind a leader at 0.5 m/s along +x, each
/// linked to the next, in a column 3 m apart; from 20 s to 40 s they form a line abreast 3 m
/// apart, hold it, and from 60 s to 80 s form the column again. `filter` is the safety
/// filter.
fn reconfiguration(seconds: f64, filter: &str) -> Summary {
    let mut text = format!(
        "name = \"column-line-column\"\n\
         [simulation]\nduration = {seconds:?}\n\
         [leader]\nkind = \"line\"\nstart = [0.0, 0.0]\nvelocity = [0.5, 0.0]\n\
         [graph]\nleader = [1.0, 1.0, 1.0, 1.0]\nlinks = [[0, 1, 1.0], [1, 2, 1.0], [2, 3, 1.0]]\n\
         [disturbance]\nkind = \"paper\"\n\
         [safety]\nfilter = \"{filter}\"\n"
    );
    for k in 0..4 {
        let column = [-3.0 * f64::from(k), 0.0];
        let line = [-4.5, 4.5 - 3.0 * f64::from(k)];
        let _ = write!(
            text,
            "[[agents]]\nkind = \"usv\"\nname = \"USV{}\"\nposition = [{:?}, {:?}]\n\
             offset = [{:?}, {:?}]\n\
             offset_schedule = [[20.0, {:?}, {:?}], [40.0, {:?}, {:?}], [60.0, {:?}, {:?}], \
             [80.0, {:?}, {:?}]]\n\
             limits = {{ tau_u = 30.0, tau_r = 10.0 }}\n",
            k + 1,
            column[0],
            column[1],
            column[0],
            column[1],
            column[0],
            column[1],
            line[0],
            line[1],
            line[0],
            line[1],
            column[0],
            column[1],
        );
    }
    let scenario = Scenario::parse(&text).unwrap();
    let rec = Simulation::new(&scenario).record(Detail::Metrics).unwrap();
    Summary::of(&rec, "reconfiguration", "improved", seconds)
}

fn worst_tracking(s: &Summary) -> f64 {
    s.tracking_error_last10s_m
        .values()
        .copied()
        .fold(0.0, f64::max)
}

/// Column to line and back: no collision, and the tracking error settles after each change
/// (over 50–60 s in the line, over 90–100 s in the column again). Measured: closest 2.137 m
/// by 60 s and 1.920 m by 100 s, worst tracking error 0.0009 m in the line and in the column.
/// This is a test of tracking moving offsets under the filter, not of the filter's safety:
/// without it the same manoeuvre also stays apart (closest 2.120 m with the APF alone), so
/// the "no collision" here has no colliding twin.
#[test]
fn a_column_forms_a_line_and_back_without_collision_and_settles() {
    for (seconds, shape) in [(60.0, "line"), (100.0, "column")] {
        let s = reconfiguration(seconds, "cbf");
        eprintln!(
            "{shape} at {seconds} s: closest {:.3} m, worst tracking error {:.4} m",
            s.min_distance_m.unwrap(),
            worst_tracking(&s)
        );
        assert!(s.collisions.is_empty(), "{:?}", s.collisions);
        assert!(s.min_distance_m.unwrap() > s.collision_distance_m);
        assert!(
            worst_tracking(&s) < 0.05,
            "{shape}: tracking error {} m over the last 10 s",
            worst_tracking(&s)
        );
    }
}

/// Vessels each on a straight path of its own: a still leader, no links, and one offset per
/// vessel moving at 0.4 m/s. Each follows its slot 16 m in 40 s, tracking it within 0.05 m
/// at the end.
#[test]
fn vessels_on_their_own_paths_follow_moving_offsets() {
    let mut text = "name = \"own-paths\"\n\
         [simulation]\nduration = 40.0\n\
         [leader]\nkind = \"line\"\nstart = [0.0, 0.0]\nvelocity = [0.0, 0.0]\n\
         [graph]\nleader = [1.0, 1.0, 1.0, 1.0]\nlinks = []\n\
         [disturbance]\nkind = \"none\"\n\
         [safety]\nfilter = \"cbf\"\n"
        .to_string();
    // Four vessels on the corners of a 20 m square, each heading for the opposite side.
    for (k, (p, v)) in [
        ([-10.0, -10.0], [0.4, 0.0]),
        ([10.0, -10.0], [0.0, 0.4]),
        ([10.0, 10.0], [-0.4, 0.0]),
        ([-10.0, 10.0], [0.0, -0.4]),
    ]
    .iter()
    .enumerate()
    {
        let _ = write!(
            text,
            "[[agents]]\nkind = \"usv\"\nname = \"USV{}\"\nposition = [{:?}, {:?}]\n\
             offset = [{:?}, {:?}]\noffset_velocity = [{:?}, {:?}]\n\
             limits = {{ tau_u = 30.0, tau_r = 10.0 }}\n",
            k + 1,
            p[0],
            p[1],
            p[0],
            p[1],
            v[0],
            v[1]
        );
    }
    let scenario = Scenario::parse(&text).unwrap();
    let rec = Simulation::new(&scenario).record(Detail::Full).unwrap();
    let s = Summary::of(&rec, "own-paths", "improved", 40.0);
    assert!(s.collisions.is_empty(), "{:?}", s.collisions);
    let end = rec.len() - 1;
    for i in 0..4 {
        // Each has come 16 m along its side, with its slot.
        let moved = (rec.agent(end, i).position - rec.agent(0, i).position).norm();
        assert!((moved - 16.0).abs() < 0.5, "USV{} moved {moved} m", i + 1);
    }
    assert!(worst_tracking(&s) < 0.05, "{}", worst_tracking(&s));
}
