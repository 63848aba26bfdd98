//! Scenario generation for large teams (`petrel generate`).
//!
//! The generated team keeps a lattice formation (spacing above r₃, so the formation itself
//! is free of avoidance forces) around a leader moving along +x, and starts the vessels where
//! they must cross each other to reach their slots. The graph is built on the formation
//! offsets and made connected, and every agent hears the leader (a broadcast reference): with
//! the leader heard by agent 0 alone, L + B's smallest eigenvalue falls with the graph's
//! depth: 100 USVs on a 4-nearest graph (random layout, seed 1), with no avoidance at all,
//! are a median 13 m from their slots after 60 s and none is within 0.5 m. Pinned, a team
//! converges as fast as avoidance lets it, which is what a crowd is generated to measure. Every vehicle gets actuator limits
//! (see [`GenerateSpec::usv_limits`]): without them a large team's first commands are too
//! big for the plants to integrate. Under those limits the APF alone lets a crowd collide, so
//! the scenario turns the CBF safety filter on (`[safety] filter = "cbf"`, `docs/safety.md`),
//! and judges collisions by the hulls' footprints (`collision_criterion = "hull"`,
//! `docs/hulls.md`) unless [`GenerateSpec::criterion`] says otherwise.

use crate::scenario::CollisionCriterion;
use petrel_apf::NeighbourGrid;
use petrel_core::Vec2;
use petrel_core::param::{self, ParamError};
use petrel_core::rng::SplitMix64;
use std::fmt::Write as _;
use std::str::FromStr;

/// Where the vessels start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// On the formation lattice rotated by 180°: every vessel crosses the centre.
    Lattice,
    /// On a circle, each sent to the slot on the far side.
    Ring,
    /// Uniformly at random in a square, at least one spacing (> r₃) apart, slots assigned at
    /// random.
    Random,
}

impl FromStr for Layout {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "lattice" => Ok(Self::Lattice),
            "ring" => Ok(Self::Ring),
            "random" => Ok(Self::Random),
            _ => Err(format!(
                "unknown layout {s:?}: expected lattice, ring or random"
            )),
        }
    }
}

/// How the communication graph is built on the formation offsets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GraphShape {
    /// Each agent linked to its K nearest (links are two-way).
    Knn(usize),
    /// Agent i linked to i + 1 (and the last to the first).
    Ring,
    /// Agents whose offsets are within R metres linked.
    Geometric(f64),
}

impl FromStr for GraphShape {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("unknown graph {s:?}: expected knn:K, ring or geometric:R");
        match s.split_once(':') {
            None if s == "ring" => Ok(Self::Ring),
            Some(("knn", k)) => k
                .parse()
                .ok()
                .filter(|&k| k > 0)
                .map(Self::Knn)
                .ok_or_else(bad),
            Some(("geometric", r)) => r
                .parse()
                .ok()
                .filter(|r: &f64| r.is_finite() && *r > 0.0)
                .map(Self::Geometric)
                .ok_or_else(bad),
            _ => Err(bad()),
        }
    }
}

/// What to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerateSpec {
    /// Number of USVs (≥ 1).
    pub usvs: usize,
    /// Number of UAVs.
    pub uavs: usize,
    /// Start layout.
    pub layout: Layout,
    /// Graph shape.
    pub graph: GraphShape,
    /// Random seed (the random layout; recorded in the scenario for gusts).
    pub seed: u64,
    /// Lattice spacing (m); must exceed r₃ = 2 m. Default 3.
    pub spacing: f64,
    /// Simulated time (s). Default 60.
    pub duration: f64,
    /// Every USV's actuator limits (|τ_u| in N, |τ_r| in N·m). Default (20, 10): a top surge
    /// speed of about 1.4 m/s. Unlimited, the paper's linear law answers formation errors of
    /// hundreds of metres with surge forces of order 10⁵ N (3.2·10⁵ N in the first 0.3 s for
    /// 1000 USVs on a ring); above about 20 m/s of surge the hull's cubic damping makes the
    /// plant too stiff for RK4 at 100 Hz and the run diverges within a second.
    pub usv_limits: (f64, f64),
    /// What counts as a collision. Default `Hull`: the footprints touching, which the filter
    /// then guards with a range of [`HULL_RANGE_M`].
    pub criterion: CollisionCriterion,
    /// `controller.link_cap` (m), or `None` for the paper's consensus law. Default
    /// [`LINK_CAP_M`].
    pub link_cap: Option<f64>,
}

/// The consensus cap generated crowds use (m): a vessel held up by the filter then pulls
/// its neighbours with at most 0.3 m of offset. On the 100-USV random crowds (seeds 1–3,
/// 250 s) it brings 66–77 of 100 hulls to their slots under the hull criterion, against 0–3
/// without it, and halves the median arrival under the hand-point criterion
/// (`docs/safety.md`, "Time to formation").
pub const LINK_CAP_M: f64 = 0.3;

/// The filter's range the generated hull-criterion scenarios use (m): above the 5.7 m at
/// which a pair closing at twice the speed cap can first have h < 0, with two CyberShip II
/// hulls' reach of 1.1275 m each from their hand points (docs/safety.md, assumption 6).
pub const HULL_RANGE_M: f64 = 6.0;

/// Every UAV's limits: collective thrust (N), twice the default 2 kg quadrotor's weight, and
/// tilt from vertical (degrees).
const UAV_LIMITS: (f64, f64) = (39.2, 35.0);

impl GenerateSpec {
    /// A spec with the default spacing and duration.
    pub fn new(usvs: usize, uavs: usize, layout: Layout, graph: GraphShape, seed: u64) -> Self {
        Self {
            usvs,
            uavs,
            layout,
            graph,
            seed,
            spacing: 3.0,
            duration: 60.0,
            usv_limits: (20.0, 10.0),
            criterion: CollisionCriterion::Hull,
            link_cap: Some(LINK_CAP_M),
        }
    }
}

/// The USV formation offsets: a centred lattice, as square as possible.
fn lattice(n: usize, spacing: f64) -> Vec<Vec2> {
    let cols = (n as f64).sqrt().ceil().max(1.0) as usize;
    let rows = n.div_ceil(cols);
    (0..n)
        .map(|k| {
            let (c, r) = ((k % cols) as f64, (k / cols) as f64);
            Vec2::new(
                (c - (cols as f64 - 1.0) / 2.0) * spacing,
                (r - (rows as f64 - 1.0) / 2.0) * spacing,
            )
        })
        .collect()
}

/// Starting hand points for the USVs, for each offset.
fn starts(spec: &GenerateSpec, offsets: &[Vec2], leader: Vec2) -> Vec<Vec2> {
    let n = offsets.len();
    match spec.layout {
        Layout::Lattice => offsets.iter().map(|d| leader - d).collect(),
        Layout::Ring => {
            // Evenly spaced on a circle (1.5 spacings apart), in the order of the slots'
            // bearings, each start on the far side of its slot.
            let radius = (n as f64 * spacing_on_ring(spec) / std::f64::consts::TAU)
                .max(offsets.iter().map(Vec2::norm).fold(0.0, f64::max) + spec.spacing);
            let bearing = |d: &Vec2| d.y.atan2(d.x);
            let mut by_bearing: Vec<usize> = (0..n).collect();
            by_bearing.sort_by(|&a, &b| {
                bearing(&offsets[a])
                    .total_cmp(&bearing(&offsets[b]))
                    .then(a.cmp(&b))
            });
            let mut out = vec![Vec2::zeros(); n];
            for (rank, &k) in by_bearing.iter().enumerate() {
                let a = std::f64::consts::PI + std::f64::consts::TAU * rank as f64 / n as f64;
                out[k] = leader + Vec2::new(a.cos(), a.sin()) * radius;
            }
            out
        }
        Layout::Random => {
            let mut rng = SplitMix64::new(spec.seed);
            // One vessel per (2 spacing)² on average: rejection sampling finishes quickly.
            let side = spec.spacing * (n as f64).sqrt() * 2.0;
            let mut placed: Vec<Vec2> = Vec::with_capacity(n);
            // Placed points by cell, a hair wider than the spacing: a point closer than the
            // spacing lies in the 3 × 3 block around. Inserting one point costs O(1), so the
            // layout costs O(N) (rebuilding a `NeighbourGrid` per point would be O(N²)).
            let cell = spec.spacing * (1.0 + 1e-9);
            let key = |p: &Vec2| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
            let mut cells: std::collections::HashMap<(i64, i64), Vec<usize>> =
                std::collections::HashMap::with_capacity(n);
            while placed.len() < n {
                let p =
                    leader + Vec2::new(rng.uniform(-side, side), rng.uniform(-side, side)) * 0.5;
                let (cx, cy) = key(&p);
                let clear = (-1..=1)
                    .flat_map(|dx| (-1..=1).map(move |dy| (cx + dx, cy + dy)))
                    .filter_map(|c| cells.get(&c))
                    .flatten()
                    .all(|&j| (placed[j] - p).norm() >= spec.spacing);
                if clear {
                    cells.entry((cx, cy)).or_default().push(placed.len());
                    placed.push(p);
                }
            }
            // A random assignment of slots (Fisher–Yates) makes paths cross.
            for i in (1..n).rev() {
                let j = (rng.next_u64() % (i as u64 + 1)) as usize;
                placed.swap(i, j);
            }
            placed
        }
    }
}

fn spacing_on_ring(spec: &GenerateSpec) -> f64 {
    spec.spacing * 1.5
}

/// Links on the offsets, symmetric, then made connected by chaining components.
fn links(shape: GraphShape, points: &[Vec2], spacing: f64) -> Vec<(usize, usize)> {
    let n = points.len();
    let mut set = std::collections::BTreeSet::new();
    let mut add = |i: usize, j: usize| {
        if i != j {
            set.insert((i.min(j), i.max(j)));
        }
    };
    match shape {
        GraphShape::Ring => {
            for i in 0..n.saturating_sub(1) {
                add(i, i + 1);
            }
            if n > 2 {
                add(n - 1, 0);
            }
        }
        GraphShape::Knn(k) => {
            // On a lattice of this spacing the k nearest lie within one cell of this size.
            let mut grid = NeighbourGrid::new(spacing * ((k as f64).sqrt() + 1.0));
            grid.rebuild(0..n, |&i| points[i]);
            let mut near: Vec<(f64, usize)> = Vec::new();
            for i in 0..n {
                near.clear();
                grid.for_each_candidate(&points[i], |&j| {
                    if j != i {
                        near.push(((points[j] - points[i]).norm(), j));
                    }
                });
                if near.len() < k.min(n - 1) {
                    near = (0..n)
                        .filter(|&j| j != i)
                        .map(|j| ((points[j] - points[i]).norm(), j))
                        .collect();
                }
                near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                for &(_, j) in near.iter().take(k) {
                    add(i, j);
                }
            }
        }
        GraphShape::Geometric(r) => {
            let mut grid = NeighbourGrid::new(r);
            grid.rebuild(0..n, |&i| points[i]);
            for i in 0..n {
                grid.for_each_candidate(&points[i], |&j| {
                    if (points[j] - points[i]).norm() <= r {
                        add(i, j);
                    }
                });
            }
        }
    }
    // Union–find, then chain the components' smallest members.
    let mut parent: Vec<usize> = (0..n).collect();
    for &(i, j) in &set {
        let (a, b) = (root(&mut parent, i), root(&mut parent, j));
        parent[a.max(b)] = a.min(b);
    }
    let mut reps: Vec<usize> = (0..n).filter(|&i| root(&mut parent, i) == i).collect();
    reps.sort_unstable();
    for w in reps.windows(2) {
        set.insert((w[0], w[1]));
    }
    set.into_iter().collect()
}

/// The root of `i` in a union–find forest, halving paths on the way.
fn root(p: &mut [usize], mut i: usize) -> usize {
    while p[i] != i {
        p[i] = p[p[i]];
        i = p[i];
    }
    i
}

/// A [`GenerateSpec`] that cannot make a valid team.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GenerateError {
    /// A parameter outside its domain (not finite, not positive, or negative).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// No USV asked for.
    #[error("usvs must be at least 1")]
    NoVessels,
    /// A formation spacing the avoidance law would act on.
    #[error("spacing must exceed r3 = 2 m, got {0}")]
    Spacing(f64),
}

/// The disturbance, the controller's link cap and the safety filter of a generated team.
fn laws(w: &mut String, spec: &GenerateSpec) {
    let _ = writeln!(w, "[disturbance]\nkind = \"paper\"\n");
    if let Some(cap) = spec.link_cap {
        let _ = writeln!(w, "[controller]\nlink_cap = {cap:?}\n");
    }
    // A crowd under actuator limits needs the filter to stay apart (docs/safety.md).
    let _ = match spec.criterion {
        CollisionCriterion::HandPoint => writeln!(w, "[safety]\nfilter = \"cbf\"\n"),
        CollisionCriterion::Hull => writeln!(
            w,
            "[safety]\nfilter = \"cbf\"\ncollision_criterion = \"hull\"\nparams = {{ range = {HULL_RANGE_M:?} }}\n"
        ),
    };
}

/// The scenario file text for `spec`.
///
/// # Errors
/// A spec that cannot make a valid team (no USV, spacing not above r₃, bad duration,
/// limits or link cap).
pub fn generate(spec: &GenerateSpec) -> Result<String, GenerateError> {
    if spec.usvs == 0 {
        return Err(GenerateError::NoVessels);
    }
    if !(spec.spacing.is_finite() && spec.spacing > 2.0) {
        return Err(GenerateError::Spacing(spec.spacing));
    }
    param::positive(&[
        ("duration", spec.duration),
        ("usv_limits.0 (tau_u)", spec.usv_limits.0),
        ("usv_limits.1 (tau_r)", spec.usv_limits.1),
    ])?;
    if let Some(cap) = spec.link_cap {
        param::positive(&[("link_cap", cap)])?;
    }
    let leader = Vec2::zeros();
    let usv_offsets = lattice(spec.usvs, spec.spacing);
    let usv_starts = starts(spec, &usv_offsets, leader);
    let uav_offsets: Vec<Vec2> = (0..spec.uavs)
        .map(|m| {
            Vec2::new(
                (m as f64 - (spec.uavs as f64 - 1.0) / 2.0) * spec.spacing,
                0.0,
            )
        })
        .collect();
    // Graph nodes: UAVs first, then USVs; built on the offsets.
    let nodes: Vec<Vec2> = uav_offsets.iter().chain(&usv_offsets).copied().collect();
    let n = nodes.len();
    let edges = links(spec.graph, &nodes, spec.spacing);

    let mut t = String::new();
    let w = &mut t;
    let _ = writeln!(
        w,
        "# Generated by `petrel generate`: {} USVs, {} UAVs, layout {:?}, graph {:?}, seed {}.",
        spec.usvs, spec.uavs, spec.layout, spec.graph, spec.seed
    );
    let _ = writeln!(
        w,
        "name = \"generated-{}usv-{}uav-{:?}-seed{}\"\n",
        spec.usvs, spec.uavs, spec.layout, spec.seed
    );
    let _ = writeln!(
        w,
        "[simulation]\nduration = {:?}\ncontrol_rate = 100.0\nsubsteps = 1\nseed = {}\n",
        spec.duration, spec.seed
    );
    let _ = writeln!(
        w,
        "[leader]\nkind = \"line\"\nstart = [0.0, 0.0]\nvelocity = [0.5, 0.0]\n"
    );
    let _ = writeln!(w, "[graph]");
    let _ = write!(w, "leader = [1.0");
    for _ in 1..n {
        let _ = write!(w, ", 1.0");
    }
    let _ = writeln!(w, "]\nlinks = [");
    for (i, j) in &edges {
        let _ = writeln!(w, "  [{i}, {j}, 1.0],");
    }
    let _ = writeln!(w, "]\n");
    laws(w, spec);
    for (m, d) in uav_offsets.iter().enumerate() {
        let p = leader + d;
        let _ = writeln!(
            w,
            "[[agents]]\nkind = \"uav\"\nname = \"UAV{}\"\nposition = [{:?}, {:?}, 10.0]\noffset = [{:?}, {:?}]\nlimits = {{ thrust = {:?}, tilt_deg = {:?} }}\n",
            m + 1,
            p.x,
            p.y,
            d.x,
            d.y,
            UAV_LIMITS.0,
            UAV_LIMITS.1
        );
    }
    for (k, (d, s)) in usv_offsets.iter().zip(&usv_starts).enumerate() {
        let target = leader + d;
        let heading = (target - s).y.atan2((target - s).x).to_degrees();
        let _ = writeln!(
            w,
            "[[agents]]\nkind = \"usv\"\nname = \"USV{}\"\nposition = [{:?}, {:?}]\nheading_deg = {:?}\noffset = [{:?}, {:?}]\nlimits = {{ tau_u = {:?}, tau_r = {:?} }}\n",
            k + 1,
            s.x,
            s.y,
            heading,
            d.x,
            d.y,
            spec.usv_limits.0,
            spec.usv_limits.1
        );
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;

    #[test]
    fn every_shape_and_layout_makes_a_valid_scenario() {
        for layout in [Layout::Lattice, Layout::Ring, Layout::Random] {
            for graph in [
                GraphShape::Knn(3),
                GraphShape::Ring,
                GraphShape::Geometric(3.5),
            ] {
                let text = generate(&GenerateSpec::new(23, 2, layout, graph, 5)).unwrap();
                let s =
                    Scenario::parse(&text).unwrap_or_else(|e| panic!("{layout:?} {graph:?}: {e}"));
                assert_eq!(s.agents().len(), 25);
                assert!(s.graph().theorem4().unwrap().positive_definite);
            }
        }
    }

    #[test]
    fn the_actuator_limits_keep_a_large_crossing_team_integrable() {
        use crate::record::Detail;
        use crate::{SimError, Simulation};
        let spec = GenerateSpec {
            duration: 2.0,
            ..GenerateSpec::new(300, 2, Layout::Ring, GraphShape::Knn(4), 3)
        };
        let text = generate(&spec).unwrap();
        let run =
            |text: &str| Simulation::new(&Scenario::parse(text).unwrap()).record(Detail::Metrics);
        assert!(run(&text).is_ok(), "the generated scenario runs");
        // The same team without limits (and without the filter, whose speed cap would hold
        // the hulls back): the first commands blow the hulls up.
        let unlimited = text
            .lines()
            .filter(|l| !l.starts_with("limits = "))
            .collect::<Vec<_>>()
            .join("\n")
            .replace("filter = \"cbf\"", "filter = \"none\"");
        assert!(matches!(run(&unlimited), Err(SimError::Diverged { .. })));
    }

    #[test]
    fn starts_are_apart_and_formation_spacing_is_above_r3() {
        for layout in [Layout::Lattice, Layout::Ring, Layout::Random] {
            let spec = GenerateSpec::new(40, 0, layout, GraphShape::Knn(4), 9);
            let offsets = lattice(40, spec.spacing);
            let s = starts(&spec, &offsets, Vec2::zeros());
            for i in 0..40 {
                for j in 0..i {
                    assert!(
                        (s[i] - s[j]).norm() >= 3.0 - 1e-9,
                        "{layout:?}: starts {i}, {j}"
                    );
                    assert!((offsets[i] - offsets[j]).norm() >= 3.0 - 1e-12);
                }
            }
        }
        assert!(
            "knn:0".parse::<GraphShape>().is_err() && "geometric:-1".parse::<GraphShape>().is_err()
        );
    }
}
