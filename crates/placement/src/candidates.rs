//! Candidate places for one object in the height map, over its profiles and the positions each
//! tries (the `spot` module checks and scores one): every one best first (`candidates`) or only the
//! best safe, stable one (`best_safe`); why none was left ([`Cause`]); each object's profiles
//! ([`profiles_of`]).

use crate::column_bound::{column_bound, ColumnTables, Runs};
use crate::height_map::{HeightMap, Profile};
use crate::load_book::LoadBook;
use crate::orient;
use crate::params::{PlaceParams, CELL};
use crate::spot::{
    candidate_at, candidate_resting_at, cost_bound, Candidate, ObjectSearch, PoseTerms, Reject,
    Want, BOUND_SLACK,
};
use cell_world::cell::Cell;
use rapier3d::math::{Pose, Real, Vector};
use std::collections::BinaryHeap;
use std::sync::Arc;

/// The check that stopped an object's most promising places when none was left: the map checks
/// in the order they are made (a position that passes one goes on to the next), then parry3d and
/// the drop test. The bench counts these per object left out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Cause {
    /// No graspable pose, or no footprint fits the inner walls at all.
    NoPose,
    /// Every position puts its top more than `max_above_rim` over the rim.
    TooHigh,
    /// Low enough somewhere, but never stable there.
    Unstable,
    /// Low and stable somewhere, but the fingers had no room beside it.
    Fingers,
    /// Passed the map checks somewhere, but out of the arm's reach there.
    Reach,
    /// Passed the map checks, but parry3d found it touching a neighbour or a wall.
    Overlap,
    /// Passed every check, but it moved, tipped or overloaded something when dropped.
    Drop,
    /// The deadline passed before any place passed its drop test.
    Deadline,
}

impl Cause {
    /// The box has no room left for the object (rather than: no pose of it fits the box at
    /// all, or the time ran out).
    pub fn box_full(self) -> bool {
        !matches!(self, Cause::NoPose | Cause::Deadline)
    }

    pub fn label(self) -> &'static str {
        match self {
            Cause::NoPose => "no pose fits",
            Cause::TooHigh => "too high everywhere",
            Cause::Unstable => "unstable",
            Cause::Fingers => "no room for the fingers",
            Cause::Reach => "out of reach",
            Cause::Overlap => "overlaps (parry3d)",
            Cause::Drop => "failed the drop test",
            Cause::Deadline => "no place tested in time",
        }
    }
}

/// Why a search found no place: the reason for people and the check that stopped it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NoPlace {
    pub reason: String,
    pub cause: Cause,
}

/// How much searching a call does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Search {
    /// Is there any place at all? Stops at the first candidate that passes the map checks.
    Any,
    /// The best place, checked with parry3d and, where needed, by a drop in rapier.
    Best,
}

/// Object `obj`'s profiles: one per orientation it may be packed in ([`orient::orientations`]
/// from its resting pose on the table). They depend only on its shape and that resting pose.
pub fn profiles_of(cell: &Cell, obj: usize) -> Vec<Profile> {
    let o = &cell.objects[obj];
    orient::orientations(o, o.rest)
        .into_iter()
        .map(|p| Profile::of(cell, obj, p.rest, p.yaw))
        .collect()
}

/// Where people put the objects of an order along the box's long side, by tenths of the order
/// (the k-th of n objects is in tenth 10 k / n): the median of BoxED's place positions
/// (`placeTranslation` x, over the inner half length; 4008 first placements of 228 scenes),
/// with the end people start from at -1. People start in a corner with the tall things (cracker
/// box, bleach, sugar box) and fill along the long side; this arm stands tall things only in the
/// half of the box nearer itself, so their end is the arm's (the box's -x).
pub const PEOPLE_ALONG: [f64; 10] = [
    -0.58, -0.47, -0.24, 0.04, 0.17, 0.34, 0.40, 0.45, 0.42, 0.42,
];

/// [`PEOPLE_ALONG`] at `progress` (share of the order packed, 0..1).
pub fn people_along(progress: f64) -> f64 {
    PEOPLE_ALONG[((progress * 10.0) as usize).min(9)]
}

/// Each object's profiles ([`profiles_of`]), sampled once: they depend only on its shape and
/// resting pose.
#[derive(Default)]
pub(crate) struct ProfileCache(Vec<Option<Arc<[Profile]>>>);

impl ProfileCache {
    pub(crate) fn of(&mut self, cell: &Cell, obj: usize) -> Arc<[Profile]> {
        if self.0.len() < cell.objects.len() {
            self.0.resize(cell.objects.len(), None);
        }
        self.0[obj]
            .get_or_insert_with(|| profiles_of(cell, obj).into())
            .clone()
    }

    pub(crate) fn set(&mut self, obj: usize, profiles: Arc<[Profile]>) {
        if self.0.len() <= obj {
            self.0.resize(obj + 1, None);
        }
        self.0[obj] = Some(profiles);
    }
}

/// Positions turned down by each map check (the first one each failed).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Rejections {
    too_high: usize,
    unstable: usize,
    fingers: usize,
    reach: usize,
}

impl Rejections {
    fn add(&mut self, reject: Reject) {
        match reject {
            Reject::TooHigh => self.too_high += 1,
            Reject::Fingers { unstable } => {
                self.unstable += unstable as usize;
                self.fingers += 1;
            }
            Reject::Reach { unstable } => {
                self.unstable += unstable as usize;
                self.reach += 1;
            }
            Reject::Unwanted => {}
        }
    }

    /// The furthest check some position got to and failed.
    pub(crate) fn cause(&self) -> Cause {
        if self.reach > 0 {
            Cause::Reach
        } else if self.fingers > 0 {
            Cause::Fingers
        } else if self.unstable > 0 {
            Cause::Unstable
        } else if self.too_high > 0 {
            Cause::TooHigh
        } else {
            Cause::NoPose
        }
    }
}

impl std::fmt::Display for Rejections {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(
            f,
            "{} too high, {} unstable, {} no room for the fingers, {} out of reach",
            self.too_high, self.unstable, self.fingers, self.reach
        )
    }
}

/// Raises `map` under candidate `c` (in pose `p`) to its top, as object `owner`.
pub(crate) fn raise(map: &mut HeightMap, p: &Profile, c: &Candidate, owner: usize) {
    let kx = ((c.x - map.origin[0]) / CELL).round() as i64;
    let ky = ((c.y - map.origin[1]) / CELL).round() as i64;
    let (nx, ny) = (map.nx as i64, map.ny as i64);
    for s in &p.samples {
        let (ix, iy) = (kx + s.mx as i64, ky + s.my as i64);
        if ix >= 0 && iy >= 0 && ix < nx && iy < ny {
            let i = (ix * ny + iy) as usize;
            if c.top > map.height[i] {
                map.height[i] = c.top;
                map.owner[i] = Some(owner);
            }
        }
    }
}

/// Every candidate for `obj` over its profiles, best first; whether any footprint fits the box at
/// all; and what the map checks turned down. `along`: where people put an object at this point
/// of the order ([`people_along`]).
#[allow(clippy::too_many_arguments)] // the search's inputs
pub(crate) fn candidates(
    cell: &Cell,
    obj: usize,
    profiles: &[Profile],
    map: &HeightMap,
    book: &LoadBook,
    params: &PlaceParams,
    search: Search,
    along: f64,
) -> (Vec<Candidate>, bool, Rejections) {
    let s = ObjectSearch::new((cell, obj), (map, book), params, along);
    let mut out = Vec::new();
    let mut fits_footprint = false;
    let mut dropped = Rejections::default();
    for (oi, p) in profiles.iter().enumerate() {
        let Some(pose) = PoseTerms::of(cell, map, obj, p, params, &s.box_) else {
            continue;
        };
        fits_footprint = true;
        for &kx in &pose.xs {
            for &ky in &pose.ys {
                match candidate_at(&s, &pose, pose.spot(p, kx, ky), Want::Every) {
                    Ok(mut c) => {
                        c.orientation = oi;
                        dropped.unstable += !c.stable as usize;
                        let done = search == Search::Any && c.excess == 0.0 && c.stable;
                        out.push(c);
                        if done {
                            return (out, true, dropped);
                        }
                    }
                    Err(reject) => dropped.add(reject),
                }
            }
        }
    }
    let id = &cell.objects[obj].id;
    log::debug!("{id}: {} candidates; dropped: {dropped}", out.len());
    sort_candidates(&mut out);
    if search == Search::Best && log::log_enabled!(log::Level::Trace) {
        trace_best_per_pose(id, profiles, &out);
    }
    (out, fits_footprint, dropped)
}

/// The first safe, stable candidate of [`candidates`]' `Search::Best` order, if any: the one of
/// least cost, the first tried among equals. Every position gets a cheap bound of its cost
/// ([`column_bound`]); the least bound pending is made tighter ([`cost_bound`]) or, when it is
/// that already, scored; the search ends when the least bound pending passes the best cost.
pub(crate) fn best_safe(
    cell: &Cell,
    obj: usize,
    profiles: &[Profile],
    map: &HeightMap,
    book: &LoadBook,
    params: &PlaceParams,
    along: f64,
) -> Option<Candidate> {
    let s = ObjectSearch::new((cell, obj), (map, book), params, along);
    let poses: Vec<Option<(PoseTerms, Runs)>> = profiles
        .iter()
        .map(|p| PoseTerms::of(cell, map, obj, p, params, &s.box_).map(|t| (t, Runs::of(p))))
        .collect();
    let w = params.weights;
    // Each bound holds only while the terms it does not measure cannot lower the cost.
    let tight = w.gap >= 0.0 && w.support >= 0.0 && w.bump >= 0.0;
    let loose = tight && w.base >= 0.0 && w.top >= 0.0 && w.above >= 0.0 && w.roll >= 0.0;
    let tables = ColumnTables::of(map);
    // (orientation, kx, ky) in the order `candidates` tries them: the index breaks ties.
    let mut tries: Vec<(usize, i64, i64)> = Vec::new();
    let mut pending = BinaryHeap::new();
    for (oi, (p, pose)) in profiles.iter().zip(&poses).enumerate() {
        let Some((pose, runs)) = pose else { continue };
        for &kx in &pose.xs {
            for &ky in &pose.ys {
                let at = pose.spot(p, kx, ky);
                let Some(bound) = column_bound(&s, pose, at, (&tables, runs)) else {
                    continue;
                };
                let bound = if loose { bound } else { f64::NEG_INFINITY };
                pending.push(Pending::new(bound, tries.len(), None));
                tries.push((oi, kx, ky));
            }
        }
    }
    let mut best: Option<(Candidate, usize)> = None;
    while let Some(next) = pending.pop() {
        if best
            .as_ref()
            .is_some_and(|(b, _)| next.bound > b.cost + BOUND_SLACK)
        {
            break;
        }
        let (oi, kx, ky) = tries[next.index];
        let (p, Some((pose, _))) = (&profiles[oi], &poses[oi]) else {
            continue;
        };
        let at = pose.spot(p, kx, ky);
        let Some(base) = next.base else {
            if let Some((bound, base)) = cost_bound(&s, pose, at) {
                let bound = if tight { bound } else { f64::NEG_INFINITY };
                pending.push(Pending::new(bound, next.index, Some(base)));
            }
            continue;
        };
        let Ok(mut c) = candidate_resting_at(&s, pose, at, base, Want::SafeStable) else {
            continue;
        };
        let i = next.index;
        let better = best
            .as_ref()
            .is_none_or(|(b, j)| c.cost.total_cmp(&b.cost).then(i.cmp(j)).is_lt());
        if better {
            c.orientation = oi;
            best = Some((c, i));
        }
    }
    best.map(|(c, _)| c)
}

/// A position waiting in [`best_safe`]: its bound so far, its index in the order tried, and its
/// resting height once the tight bound has measured it.
struct Pending {
    bound: f64,
    index: usize,
    base: Option<f64>,
}

impl Pending {
    fn new(bound: f64, index: usize, base: Option<f64>) -> Pending {
        Pending { bound, index, base }
    }
}

// The heap pops the least bound first.
impl Ord for Pending {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other
            .bound
            .total_cmp(&self.bound)
            .then(other.index.cmp(&self.index))
    }
}

impl PartialOrd for Pending {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl PartialEq for Pending {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other).is_eq()
    }
}

impl Eq for Pending {}

/// Safe candidates first (by cost); then the least overloading. The sort is stable and the
/// candidates come in a fixed order, so ties always break the same way.
fn sort_candidates(out: &mut [Candidate]) {
    out.sort_by(|a, b| {
        (a.excess > 0.0)
            .cmp(&(b.excess > 0.0))
            .then(b.stable.cmp(&a.stable))
            .then(a.excess.total_cmp(&b.excess))
            .then(a.cost.total_cmp(&b.cost))
    });
}

/// The best candidate of each pose, for comparing orientations (`--log trace`).
fn trace_best_per_pose(id: &str, profiles: &[Profile], out: &[Candidate]) {
    let mut seen: Vec<usize> = Vec::new();
    for c in out {
        if !seen.contains(&c.orientation) {
            seen.push(c.orientation);
            let p = &profiles[c.orientation];
            log::trace!(
                "{id}: best in pose {} ({:.3} m high): cost {:.4} at ({:.3}, {:.3}), top {:.3}, \
                 excess {:.2}, stable {}",
                c.orientation,
                p.height,
                c.cost,
                c.x,
                c.y,
                c.top,
                c.excess,
                c.stable
            );
        }
    }
}

/// World body pose with the profile's body origin at box (x, y) and its lowest point at box
/// height z.
pub(crate) fn candidate_pose(cell: &Cell, p: &Profile, x: f64, y: f64, z: f64) -> Pose {
    let local = Pose::from_parts(
        Vector::new(x as Real, y as Real, (z - p.mins[2]) as Real),
        orient::rotation(p.rest, p.yaw),
    );
    cell.box_frame * local
}
