//! The physics check of a candidate place: drop the object there in a copy of the world, let it
//! settle, and see where it went.
//!
//! The copy ([`Cell::fork`]) has the episode's bodies, contacts and sleep states; the held object
//! is let go at its release pose (4 mm above its resting height, as the arm releases it) and the
//! copy runs `settle` seconds of simulated time. The episode's own world is not touched, and the
//! copy is stepped on this thread, so the check is as deterministic as the episode.

use crate::params::{PlaceParams, SAFETY};
use cell_world::box_fit::box_fit;
use cell_world::cell::{Cell, GRAVITY};
use cell_world::{loads, touch};
use rapier3d::math::{Pose, Vector};

/// What happened to a dropped object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// How far (m) it moved from the release pose, and how much it turned (rad).
    pub moved: f64,
    pub tilt: f64,
    /// It ended in the box (the success criterion with the parameters' `max_above_rim`).
    pub in_box: bool,
    /// The drop overloaded a fragile object in the box ([`DropLoad::overloaded`]): it does
    /// not condemn every later place in a box whose fragile objects already carry loads, only
    /// those that add to them.
    pub overload: bool,
    /// It knocked an object that was in the box out of it (a ball off the top of a can).
    pub displaces: bool,
    /// When the test ended: the smallest load limit (N) of the fragile objects it rested on,
    /// directly or through what it rests on (`None`: nothing fragile).
    pub weakest_below: Option<f64>,
    /// Its body pose (world) when the test ended: where it is expected to settle.
    pub settled: Pose,
    /// The highest peak load on a fragile object in the box, as a share of its limit (0: none).
    pub peak_share: f64,
}

impl Verdict {
    pub fn accepted(&self, params: &PlaceParams) -> bool {
        self.moved < params.max_move && self.tilt < params.max_tilt && self.harmless()
    }

    /// It stayed in the box, overloaded nothing and knocked nothing out.
    pub fn harmless(&self) -> bool {
        self.in_box && !self.overload && !self.displaces
    }

    /// As a place that did not come to rest (it goes on sliding, rolling or tipping): harmless,
    /// and on nothing fragile that the dropped object's whole weight (N) would load past
    /// [`END_SHARE`] of its limit (a tin tipping onto an egg carton might; a bread, 1 N, on
    /// fruit that bears 3 N does not).
    pub fn fallback(&self, weight: f64) -> bool {
        self.harmless()
            && self
                .weakest_below
                .is_none_or(|limit| weight <= END_SHARE * limit)
    }
}

/// Least load (N) a drop must add to a fragile object, plus a tenth of the dropped object's
/// weight, to count as overloading it: below that it is the solver's noise on a settled pile.
pub const ADDED_LOAD: f64 = 0.1;

/// Share of a fragile object's load limit a drop's peak may reach: a pile settles on after the
/// test (a tin leaning a little more onto an egg carton), so the test keeps a margin.
pub const PEAK_SHARE: f64 = 0.85;

/// Share of a fragile object's load limit its load may reach at the end of a drop test: the
/// pile goes on settling for seconds after the test (later placements press on it too), and
/// loads measured so grew to 1.2-1.6 times the test's own, so the load the object is left
/// carrying keeps the margin the load book keeps ([`SAFETY`]).
pub const END_SHARE: f64 = SAFETY;

/// Release points (m) beside a place on something fragile that must not overload it either:
/// the share of a weight that rests on two supports turns on fractions of a millimetre, and
/// no arm lets go that exactly.
pub const NUDGES: [(f32, f32); 2] = [(0.0015, 0.0015), (-0.0015, -0.0015)];

/// What a drop test saw on one fragile object (N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DropLoad {
    /// Before the drop, at the end of the test (its last 0.05 s), and the peak (averaged as the
    /// episode averages it).
    pub before: f64,
    pub end: f64,
    pub peak: f64,
    pub limit: f64,
}

impl DropLoad {
    /// The drop overloads it: one already over its limit only if the drop adds more than `added`
    /// to it; otherwise if the peak passes [`PEAK_SHARE`] of the limit or the end [`END_SHARE`],
    /// and by more than `added` over what it carried before (a drop that wakes a loaded pile
    /// and adds nothing to it is no overload).
    pub fn overloaded(&self, added: f64) -> bool {
        let adds = |load: f64| load > self.before + added;
        if self.before > self.limit {
            adds(self.end)
        } else {
            (self.peak > PEAK_SHARE * self.limit && adds(self.peak))
                || (self.end > END_SHARE * self.limit && adds(self.end))
        }
    }
}

/// Drops object `obj` (held or on the table) at body pose `pose` in a copy of the cell: what
/// it saw, and which objects it knocked out of the box (in it before, not after).
pub fn drop_test(
    cell: &Cell,
    obj: usize,
    pose: &Pose,
    placed: &[usize],
    params: &PlaceParams,
) -> (Verdict, Vec<usize>) {
    let mut fork = released_at(cell, obj, pose);
    let steps = settle_steps(&fork, params);
    let window = ((0.05 / fork.dt).ceil() as usize).clamp(1, steps);
    // Each fragile object's limit and the load it carries now, before the drop.
    let fragile: Vec<(usize, f64, f64)> = placed
        .iter()
        .filter_map(|&f| {
            let limit = fork.objects[f].spec.load_limit?;
            Some((f, limit, loads::load_on(cell, f)))
        })
        .collect();
    let added = ADDED_LOAD + 0.1 * fork.objects[obj].spec.mass * GRAVITY;
    let in_box_before = in_the_box(&fork, placed, params);
    let mut load = vec![0.0; fragile.len()];
    // Peaks as the episode measures them: a tipping bottle that hits a peach overloads it.
    let mut monitor = loads::LoadMonitor::new(&fork);
    for k in 0..steps {
        fork.world.step();
        monitor.update(&fork);
        if k + window >= steps {
            for (sum, (f, _, _)) in load.iter_mut().zip(&fragile) {
                *sum += loads::load_on(&fork, *f);
            }
        }
    }
    let seen: Vec<DropLoad> = load
        .iter()
        .zip(&fragile)
        .map(|(sum, &(f, limit, before))| DropLoad {
            before,
            end: sum / window as f64,
            peak: monitor.peak(&fork, f).map_or(0.0, |p| p.peak_load),
            limit,
        })
        .collect();
    let end = fork.object_pose(obj);
    let knocked_out = out_of_the_box(&fork, &in_box_before, params);
    // A ball that rolls a little has not tipped over.
    let round = fork.objects[obj].spec.shape == catalog::Shape::Sphere;
    let verdict = Verdict {
        moved: (end.translation - pose.translation).length() as f64,
        tilt: if round {
            0.0
        } else {
            end.rotation.angle_between(pose.rotation) as f64
        },
        in_box: box_fit(&fork, obj).in_box(params.max_above_rim),
        weakest_below: loads::below(&fork, obj)
            .into_iter()
            .filter_map(|i| fork.objects[i].spec.load_limit)
            .reduce(f64::min),
        overload: seen.iter().any(|l| l.overloaded(added)),
        displaces: !knocked_out.is_empty(),
        settled: end,
        peak_share: seen.iter().map(|l| l.peak / l.limit).fold(0.0, f64::max),
    };
    (verdict, knocked_out)
}

/// A copy of the cell with object `obj` let go, at rest, at body pose `pose`.
fn released_at(cell: &Cell, obj: usize, pose: &Pose) -> Cell {
    let mut fork = cell.fork();
    let body = fork.objects[obj].body;
    fork.world
        .impulse_joints
        .remove_joints_attached_to_rigid_body(body);
    touch::set_touches_static(&mut fork, obj, true);
    let b = &mut fork.world.bodies[body];
    b.set_position(*pose, true);
    b.set_linvel(Vector::ZERO, true);
    b.set_angvel(Vector::ZERO, true);
    fork
}

/// The steps of a drop test's settle.
fn settle_steps(cell: &Cell, params: &PlaceParams) -> usize {
    ((params.settle / cell.dt).ceil() as usize).max(1)
}

/// Of `objects`, those in the box now.
fn in_the_box(cell: &Cell, objects: &[usize], params: &PlaceParams) -> Vec<usize> {
    objects
        .iter()
        .copied()
        .filter(|&i| box_fit(cell, i).in_box(params.max_above_rim))
        .collect()
}

/// Of `were_in`, those not in the box now.
fn out_of_the_box(cell: &Cell, were_in: &[usize], params: &PlaceParams) -> Vec<usize> {
    were_in
        .iter()
        .copied()
        .filter(|&i| !box_fit(cell, i).in_box(params.max_above_rim))
        .collect()
}

/// The objects in the box that leave it in a drop test's time with nothing dropped (object
/// `obj` out of the way): a pile that sheds one of them by itself would make every drop look
/// like it knocked that one out.
fn leave_by_themselves(
    cell: &Cell,
    obj: usize,
    placed: &[usize],
    params: &PlaceParams,
) -> Vec<usize> {
    let mut away = cell.object_pose(obj);
    away.translation.z += 100.0;
    let mut fork = released_at(cell, obj, &away);
    let in_box_before = in_the_box(&fork, placed, params);
    for _ in 0..settle_steps(&fork, params) {
        fork.world.step();
    }
    out_of_the_box(&fork, &in_box_before, params)
}

/// The drop tests of one placement (object `obj` into the box of `placed`): a drop knocks out
/// only what would not leave the box by itself (`leave_by_themselves`, found once, when a
/// drop first seems to knock something out).
pub struct Drops<'a> {
    cell: &'a Cell,
    obj: usize,
    placed: &'a [usize],
    params: &'a PlaceParams,
    leave_alone: Option<Vec<usize>>,
    /// Drop tests run so far, the nudged ones too.
    pub runs: usize,
}

impl<'a> Drops<'a> {
    pub fn new(cell: &'a Cell, obj: usize, placed: &'a [usize], params: &'a PlaceParams) -> Self {
        Drops {
            cell,
            obj,
            placed,
            params,
            leave_alone: None,
            runs: 0,
        }
    }

    /// The drop test at body pose `pose`; one accepted onto something fragile is dropped at the
    /// [`NUDGES`] too and overloads if any of them does.
    pub fn test(&mut self, pose: &Pose) -> Verdict {
        let (cell, obj, placed, params) = (self.cell, self.obj, self.placed, self.params);
        let (mut verdict, knocked_out) = drop_test(cell, obj, pose, placed, params);
        self.runs += 1;
        if verdict.displaces {
            let alone = self
                .leave_alone
                .get_or_insert_with(|| leave_by_themselves(cell, obj, placed, params));
            verdict.displaces = knocked_out.iter().any(|i| !alone.contains(i));
        }
        if verdict.accepted(params) && verdict.weakest_below.is_some() {
            self.drop_beside(pose, &mut verdict);
        }
        verdict
    }

    /// Drops at the [`NUDGES`] beside `pose`: `verdict` overloads if any of them does.
    fn drop_beside(&mut self, pose: &Pose, verdict: &mut Verdict) {
        for (dx, dy) in NUDGES {
            let mut nudged = *pose;
            nudged.translation.x += dx;
            nudged.translation.y += dy;
            let (seen, _) = drop_test(self.cell, self.obj, &nudged, self.placed, self.params);
            self.runs += 1;
            verdict.overload |= seen.overload;
            verdict.peak_share = verdict.peak_share.max(seen.peak_share);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::CLEARANCE;
    use cell_world::cell::{Cell, CellConfig};

    /// Object `i`'s pose resting in the box at box (x, y) with its lowest point at height z.
    fn resting(c: &Cell, i: usize, x: f32, y: f32, z: f32) -> Pose {
        let (mins, _) = c.objects[i].aabb_at(0.0);
        c.box_frame * Pose::from_parts(Vector::new(x, y, z - mins.z), c.objects[i].rest)
    }

    /// A cell of `items` with each of `set` (object, height of its lowest point) resting at box
    /// (-0.08, 0), after `steps` physics steps.
    fn settled(items: &[&str], set: &[(usize, f32)], steps: usize) -> Cell {
        let items: Vec<String> = items.iter().map(|s| s.to_string()).collect();
        let mut c =
            Cell::new(&CellConfig::default(), &catalog::Catalog::builtin(), &items).expect("cell");
        for &(i, z) in set {
            let pose = resting(&c, i, -0.08, 0.0, z);
            c.world.bodies[c.objects[i].body].set_position(pose, true);
        }
        for _ in 0..steps {
            c.step();
        }
        c
    }

    #[test]
    fn a_drop_overloads_what_it_adds_load_to_past_the_margins() {
        let carton = |before, end, peak| DropLoad {
            before,
            end,
            peak,
            limit: 3.0,
        };
        // Within both margins.
        assert!(!carton(0.5, 1.5, 2.0).overloaded(0.2));
        // Its peak past 0.85 of the limit, or the load it is left with past 0.6.
        assert!(carton(0.5, 1.5, 2.7).overloaded(0.2));
        assert!(carton(0.5, 2.0, 2.0).overloaded(0.2));
        // Already carrying 2.4 N: a drop that wakes the pile and adds nothing is no overload.
        assert!(!carton(2.4, 2.5, 2.6).overloaded(0.2));
        assert!(carton(2.4, 2.7, 2.7).overloaded(0.2));
        // Already over its limit: only what the drop leaves on it counts.
        assert!(!carton(3.2, 3.3, 9.0).overloaded(0.2));
        assert!(carton(3.2, 3.5, 3.5).overloaded(0.2));
    }

    #[test]
    fn a_drop_that_goes_on_moving_is_a_fallback_only_onto_what_its_weight_cannot_overload() {
        let ended_on = |weakest_below| Verdict {
            moved: 0.05,
            tilt: 0.9,
            in_box: true,
            overload: false,
            displaces: false,
            weakest_below,
            settled: Pose::IDENTITY,
            peak_share: 0.0,
        };
        let (bread, tin) = (0.98, 4.1);
        assert!(ended_on(None).fallback(tin));
        // A peach bears 3 N: a bread's 1 N keeps within 60% of it, a tin's 4 N does not.
        assert!(ended_on(Some(3.0)).fallback(bread));
        assert!(!ended_on(Some(3.0)).fallback(tin));
        // A strawberry bears 1 N.
        assert!(!ended_on(Some(1.0)).fallback(bread));
        let knocks_out = Verdict {
            displaces: true,
            ..ended_on(None)
        };
        assert!(!knocks_out.fallback(bread), "harmless first");
    }

    #[test]
    fn an_egg_carton_already_overloaded_does_not_fail_a_drop_that_adds_nothing_to_it() {
        // The mustard (1 kg) stands on the carton (load limit 3 N).
        let items = [
            "100 half egg carton",
            "006 mustard bottle",
            "012 strawberry",
        ];
        let c = settled(&items, &[(0, 0.0), (1, 0.0705)], 240);
        assert!(loads::load_on(&c, 0) > 3.0, "the carton is overloaded");
        let params = PlaceParams::default();
        let far_corner = resting(&c, 2, 0.14, 0.08, CLEARANCE as f32);
        let (v, _) = drop_test(&c, 2, &far_corner, &[0, 1], &params);
        assert!(v.accepted(&params), "{v:?}");
    }

    #[test]
    fn a_place_on_something_fragile_is_dropped_beside_it_too() {
        let c = settled(&["100 half egg carton", "012 strawberry"], &[(0, 0.0)], 60);
        let params = PlaceParams::default();
        let mut drops = Drops::new(&c, 1, &[0], &params);
        let far_corner = resting(&c, 1, 0.14, 0.08, CLEARANCE as f32);
        assert!(drops.test(&far_corner).accepted(&params));
        assert_eq!(drops.runs, 1);
        let (mins, maxs) = c.objects[0].aabb_at(0.0);
        let top = maxs.z - mins.z;
        let on_carton = resting(&c, 1, -0.08, 0.0, top + CLEARANCE as f32);
        let v = drops.test(&on_carton);
        assert!(v.accepted(&params) && v.weakest_below.is_some(), "{v:?}");
        assert_eq!(drops.runs, 2 + NUDGES.len());
    }

    #[test]
    fn an_object_that_leaves_the_box_by_itself_is_told_from_one_a_drop_knocks_out() {
        let mut c = settled(&["005 tomato soup can", "012 strawberry"], &[(0, 0.0)], 60);
        let can = c.objects[0].body;
        let params = PlaceParams::default();
        let far_corner = resting(&c, 1, 0.14, 0.08, CLEARANCE as f32);
        assert!(leave_by_themselves(&c, 1, &[0], &params).is_empty());
        // The can, in the box, flies up out of it within the test's time, drop or not.
        c.world.bodies[can].set_linvel(Vector::new(0.0, 0.0, 3.0), true);
        let (v, knocked_out) = drop_test(&c, 1, &far_corner, &[0], &params);
        assert!(v.displaces && knocked_out == [0], "{v:?}");
        assert_eq!(leave_by_themselves(&c, 1, &[0], &params), [0]);
    }
}
