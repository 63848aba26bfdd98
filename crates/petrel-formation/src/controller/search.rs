//! Who each agent sees: every USV's avoidance neighbours and the safety filter's, found by
//! all pairs or on the neighbour grid, a contiguous run of vessels per lane, and each UAV's.

use super::{FormationController, Views};
use crate::stages::{NeighbourChannel, NeighbourView, SafetyFilter};
use crate::types::{AgentKind, AgentMeasurement, NeighbourSearch, SMALL_TEAM};
use petrel_altitude::AltitudeController;
use petrel_apf::{CollisionAvoidance, NeighbourGrid, VesselState};
use petrel_core::Vec2;
use petrel_core::obstacle::Obstacle;
use petrel_observer::DisturbanceObserver;
use rayon::prelude::*;

/// The working memory of one thread of a step: the candidates and neighbours of the vessel it
/// is serving, and what it found for every vessel it served. Aligned to two cache lines so
/// that two threads pushing to their own lanes never write to one line.
#[derive(Debug, Clone, Default)]
#[repr(align(128))]
pub(super) struct Lane {
    /// (agent, state) of one vessel's neighbours as found, before sorting by agent.
    found: Vec<(usize, VesselState)>,
    /// Through a channel that is not ideal: the channel's view of each of `found`.
    seen: Vec<NeighbourView>,
    /// What the lane's vessels were served.
    pub(super) out: LaneOutput,
}

/// What [`SearchInputs::serve`] writes: apart from a lane's candidates and views, which it reads.
#[derive(Debug, Clone, Default)]
pub(super) struct LaneOutput {
    /// The avoidance law's neighbours of the vessel being served.
    neighbours: Vec<VesselState>,
    /// The safety filter's neighbours of the vessels served, one run per vessel.
    pub(super) views: Vec<NeighbourView>,
    /// (agent, avoidance acceleration, start and end of its run of views).
    served: Vec<(usize, Vec2, usize, usize)>,
}

impl Lane {
    pub(super) fn with_capacity(n: usize) -> Self {
        Self {
            found: Vec::with_capacity(n),
            seen: Vec::new(),
            out: LaneOutput {
                neighbours: Vec::with_capacity(n),
                views: Vec::new(),
                served: Vec::with_capacity(n),
            },
        }
    }
}

/// Where an agent's neighbours for the safety filter are: `lanes[lane].views[start..end]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct ViewRange {
    pub(super) lane: usize,
    pub(super) start: usize,
    pub(super) end: usize,
}

/// A value alone on its cache lines, so that threads writing to neighbouring ones do not
/// slow each other down.
#[derive(Debug, Clone, Default)]
#[repr(align(128))]
pub(super) struct Padded<T>(pub(super) T);

impl<O, A, H, C, S> FormationController<O, A, H, C, S>
where
    O: DisturbanceObserver,
    A: CollisionAvoidance,
    H: AltitudeController,
    C: NeighbourChannel,
    S: SafetyFilter,
{
    /// Every USV's avoidance acceleration into `avoidance_acc`, and its neighbours for the
    /// safety filter into the lanes' views. Each vessel's neighbours are the other USVs within
    /// range, seen through the channel, in index order whatever the search, so the grid and
    /// all pairs give bit-identical forces. With the grid, each lane serves a contiguous run
    /// of the vessels in grid order, on its thread when there are several, and reads the
    /// channel's views of their neighbours there.
    pub(super) fn avoid(&mut self, measurements: &[AgentMeasurement], views: Views) {
        let n = measurements.len();
        let Self {
            kinds,
            avoidance,
            channel,
            filter,
            vessels,
            avoidance_acc,
            lanes,
            view_ranges,
            grid,
            search,
            traffic,
            obstacles,
            ..
        } = self;
        avoidance_acc.clear();
        avoidance_acc.resize(n, Vec2::zeros());
        for lane in lanes.iter_mut() {
            lane.out.views.clear();
            lane.out.served.clear();
        }
        if !S::PASS_THROUGH {
            view_ranges.fill(ViewRange::default());
        }
        let (avoid_range, filter_range) = (avoidance.detection_radius(), filter.range());
        let range = avoid_range.max(filter_range);
        // No range (no avoidance, no filter) needs no neighbours at all.
        if range <= 0.0 {
            return;
        }
        let near = SearchInputs {
            measurements,
            avoidance: &*avoidance,
            avoid_range,
            filter_range: if S::PASS_THROUGH { 0.0 } else { filter_range },
            range,
            traffic,
            obstacles,
        };
        let usvs = measurements
            .iter()
            .zip(kinds.iter())
            .enumerate()
            .filter(|(_, (_, kind))| **kind == AgentKind::Usv)
            .map(|(i, (m, _))| (i, VesselState::new(m.position, m.velocity, m.heading)));
        let channel = (views == Views::Channel).then_some(&*channel);
        // For small teams testing every pair is cheaper than building the grid.
        if n <= SMALL_TEAM || *search == NeighbourSearch::AllPairs {
            vessels.clear();
            vessels.extend(usvs);
            near.serve_all_pairs(vessels, &mut lanes[0], channel);
        } else {
            grid.rebuild(usvs, |(_, v)| v.position);
            near.serve_grid(grid, lanes, channel);
        }
        for (l, lane) in lanes.iter().enumerate() {
            for &(i, acc, start, end) in &lane.out.served {
                avoidance_acc[i] = acc;
                if !S::PASS_THROUGH {
                    view_ranges[i] = ViewRange {
                        lane: l,
                        start,
                        end,
                    };
                }
            }
        }
    }

    /// Every UAV's neighbours for the safety filter into lane 0's views: the other UAVs
    /// within its range in the x-y plane, whatever their altitudes (so horizontal separation
    /// keeps them apart in 3-D too), seen through the channel. All pairs: teams carry few
    /// UAVs.
    pub(super) fn uav_views(&mut self, measurements: &[AgentMeasurement], seen: Views) {
        let range = self.filter.range();
        if S::PASS_THROUGH || range <= 0.0 {
            return;
        }
        let Self {
            kinds,
            channel,
            lanes,
            view_ranges,
            ..
        } = self;
        let views = &mut lanes[0].out.views;
        let uavs = || (0..kinds.len()).filter(|&i| kinds[i] == AgentKind::Uav);
        for i in uavs() {
            let start = views.len();
            for j in uavs().filter(|&j| j != i) {
                let gap = measurements[j].position - measurements[i].position;
                if gap.norm_squared() <= range * range {
                    views.push(if seen == Views::Measured {
                        NeighbourView::current(j, &measurements[j])
                    } else {
                        channel.view(i, j, &measurements[j])
                    });
                }
            }
            view_ranges[i] = ViewRange {
                lane: 0,
                start,
                end: views.len(),
            };
        }
    }
}

/// Whether `other` is within `r` (m) of `own`.
fn within(r: f64, own: &VesselState, other: &VesselState) -> bool {
    (other.position - own.position).norm_squared() <= r * r
}

/// What the search for one vessel's neighbours reads: shared by the step's threads.
struct SearchInputs<'a, A> {
    measurements: &'a [AgentMeasurement],
    avoidance: &'a A,
    /// The avoidance law's range and the filter's (0 when there is no filter), and the larger.
    avoid_range: f64,
    filter_range: f64,
    range: f64,
    traffic: &'a [NeighbourView],
    obstacles: &'a [Obstacle],
}

impl<A: CollisionAvoidance> SearchInputs<'_, A> {
    /// Every vessel of a small team, each tested against all others, served into `lane`.
    fn serve_all_pairs<C: NeighbourChannel>(
        &self,
        vessels: &[(usize, VesselState)],
        lane: &mut Lane,
        channel: Option<&C>,
    ) {
        for &(i, own) in vessels {
            lane.found.clear();
            let others = vessels
                .iter()
                .filter(|(j, v)| *j != i && within(self.range, &own, v));
            lane.found.extend(others);
            self.hear_and_serve(lane, channel, i, &own);
        }
    }

    /// Vessel i at `own`, its candidates in `lane.found`: through `channel`, their views into
    /// `lane.seen`; then [`Self::serve`].
    fn hear_and_serve<C: NeighbourChannel>(
        &self,
        lane: &mut Lane,
        channel: Option<&C>,
        i: usize,
        own: &VesselState,
    ) {
        let seen = channel.map(|channel| {
            lane.seen.clear();
            let views =
                (lane.found.iter()).map(|&(j, _)| channel.view(i, j, &self.measurements[j]));
            lane.seen.extend(views);
            &lane.seen[..]
        });
        self.serve(&mut lane.out, &lane.found, seen, i, own);
    }

    /// Every vessel of `grid`, in grid order, a contiguous run per lane (on the lanes' threads
    /// when there are several): consecutive queries touch neighbouring cells, and the grid's
    /// own copies of the states, which keeps large fleets in cache.
    fn serve_grid<C: NeighbourChannel>(
        &self,
        grid: &NeighbourGrid<(usize, VesselState)>,
        lanes: &mut [Lane],
        channel: Option<&C>,
    ) {
        let range = self.range;
        let per = grid.len().div_ceil(lanes.len());
        let serve_run = |(l, lane): (usize, &mut Lane)| {
            for k in l * per..((l + 1) * per).min(grid.len()) {
                let (i, own) = *grid.item(k);
                lane.found.clear();
                grid.for_each_candidate_of(k, |&(j, v)| {
                    if j != i && within(range, &own, &v) {
                        lane.found.push((j, v));
                    }
                });
                lane.found.sort_unstable_by_key(|&(j, _)| j);
                self.hear_and_serve(lane, channel, i, &own);
            }
        };
        if lanes.len() > 1 {
            lanes.par_iter_mut().enumerate().for_each(serve_run);
        } else {
            lanes.iter_mut().enumerate().for_each(serve_run);
        }
    }

    /// Vessel i at `own`, with its candidates (j, true state) in agent order in `found`: its
    /// avoidance acceleration and the run of its filter's neighbours, into `out`. Each
    /// candidate is seen as the channel's view of it in `seen`, beside it (the truth when
    /// there is none), and the view is shared by avoidance and the filter.
    fn serve(
        &self,
        out: &mut LaneOutput,
        found: &[(usize, VesselState)],
        seen: Option<&[NeighbourView]>,
        i: usize,
        own: &VesselState,
    ) {
        let LaneOutput {
            neighbours,
            views,
            served,
        } = out;
        let (avoid_range, filter_range) = (self.avoid_range, self.filter_range);
        neighbours.clear();
        let start = views.len();
        for (k, &(j, truth)) in found.iter().enumerate() {
            let view = seen.map(|seen| seen[k]);
            let seen = view.map_or(truth, |v| v.vessel());
            // Candidates are within the larger range already.
            if avoid_range >= self.range || within(avoid_range, own, &truth) {
                neighbours.push(seen);
            }
            if filter_range > 0.0 && within(filter_range, own, &truth) {
                views
                    .push(view.unwrap_or_else(|| NeighbourView::current(j, &self.measurements[j])));
            }
        }
        // Traffic after the team, so neighbours stay in index order.
        for &view in self.traffic {
            let seen = view.vessel();
            if avoid_range > 0.0 && within(avoid_range, own, &seen) {
                neighbours.push(seen);
            }
            if filter_range > 0.0 && within(filter_range, own, &seen) {
                views.push(view);
            }
        }
        let acc = if avoid_range > 0.0 {
            (self.avoidance).acceleration_among(own, neighbours, self.obstacles)
        } else {
            Vec2::zeros()
        };
        served.push((i, acc, start, views.len()));
    }
}
