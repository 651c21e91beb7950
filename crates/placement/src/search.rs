//! Where to put the next object in the box: a height-map search over the object's orientations,
//! scored like the strongest published placers, then checked in rapier itself.
//!
//! 1. The box floor is rasterised in 5 mm cells ([`crate::CELL`]); each cell's height is a ray cast
//!    straight down against the objects already in the box (their real, settled poses), and
//!    remembers which object it hit ([`HeightMap`]).
//! 2. Orientations: the object's stable resting poses times yaws that a top-down grasp can hold
//!    ([`crate::orient`]). For each, its underside is sampled on the same grid ([`Profile`]), so at a
//!    grid position the object rests at the largest difference between box height and underside
//!    height under its footprint: it sinks until some part touches (fruit settles between cans).
//! 3. Candidate positions, as Wang & Hauser (ICRA 2019) and Zhao et al. (TOG 2023) take them: the
//!    footprint against a wall or against a step of the height map (where an equal-height region
//!    ends), on either side of it, and a finger's width away from it; every combination of such x
//!    and y positions inside the walls (3 mm gap, [`crate::WALL_GAP`]).
//! 4. Kept when the top stands at most `max_above_rim` over the rim and the fingers fit: the
//!    strips where they pass down beside the object (12 mm thick, 20 mm wide, to 3 cm below its
//!    top) are clear of neighbours and walls. Stable by the map (on the floor, or its centre of
//!    mass over what it touches with at least [`crate::MIN_SUPPORT`] of its flat underside supported)
//!    comes first; a place the map calls unstable is still tried after every stable one, since
//!    the drop test has the last word (bread lying over fruit often stays put).
//! 5. Score ([`crate::Weights`]), lower first: deepest bottom first with least gap left under it
//!    (height-map minimisation), a low top (below the rim if it can be), the far end of the box
//!    (as far as the arm reaches in that pose; a pose it does not carry to the far wall, a tall
//!    item standing, from the arm's wall out) and its left side first (people start in a corner
//!    and fill along the long side; in a pose that reaches only near the arm's wall, its centre
//!    nearest the left wall); poorly
//!    supported spots, footprints that waste the corners of their bounding rectangle (a box
//!    turned 45 degrees), large footprints (a tall item standing leaves floor for the rest), steps
//!    between its top and the surface around it (a level surface leaves room for wide flat things
//!    packed last, as bread and bananas are), a round thing resting with its centre above the rim
//!    (it rolls off what it tops) and regrasps cost extra; and `pose` adds the share of people's
//!    releases that had another face up ([`crate::people_faces`]): a bleach cleanser lying
//!    flat leaves a level surface, but people stood it upright 95% of the time, and the floor it
//!    would take is what the rest of the order needs.
//!    A place an object fell out of before is not chosen for it again
//!    ([`PlacementSearch::fell_from`]).
//! 6. Loads: the object's weight is shared among the objects under it and passed down through what
//!    supports them ([`LoadBook`]); a candidate is safe if every fragile object stays below
//!    [`crate::SAFETY`] of its load limit; unsafe ones come after every safe one.
//!    The arm must reach the place: carried out from the base along the place's bearing with its
//!    bottom 2 cm over the rim, over what stands between the arm's wall and the place
//!    ([`HeightMap::approach`]) and over what stands within 1 cm of it, the TCP has to be within
//!    reach ([`cell_world::reach::reaches`]), so tall objects go nearer the arm.
//! 7. Lookahead ([`crate::lookahead`], [`crate::LOOKAHEAD`] best distinct candidates, and the best safe, stable one of each
//!    other face up): one that takes the last place of an object still on the table goes after
//!    those that do not. Each robust object that has a place now must still have one with the
//!    candidate's footprint raised to its top; the fragile ones, which go on top last, must fit
//!    together over what the robust ones will fill (their volume poured into the lowest cells,
//!    [`HeightMap::pour`]), each taking its best place in turn. The greedy score alone gave the
//!    last flat patch to whatever came first, and the bread, banana or egg carton packed last
//!    found nothing ("too high everywhere"); two bleach cleansers standing, as people stand them,
//!    leave no room above the rim for two egg cartons, lying down they do.
//! 8. Candidates in that order are checked with parry3d against the objects and walls (at least
//!    2 mm from each, lifted by up to 9 mm); one that does not rest flat on the floor is then
//!    dropped in a copy of the world
//!    ([`verify`]): accepted if it moved less than 2 cm, tilted less than 15 degrees, is in the box,
//!    overloads nothing fragile (its peak load, averaged as the episode averages it, within
//!    [`verify::PEAK_SHARE`] of the limit and the load it is left carrying within
//!    [`verify::END_SHARE`], or no more than before the drop; one already over its limit only if
//!    the drop adds to it) and knocks nothing out of the box; otherwise the next (at most
//!    `verify_budget` drops a placement; when all fail, the first that at least stayed in the
//!    box, did no harm and ended on nothing fragile that its whole weight would load past
//!    [`verify::END_SHARE`] of its limit).

use crate::candidates::{candidate_pose, candidates, ProfileCache};
pub use crate::candidates::{people_along, profiles_of, Cause, NoPlace, Search, PEOPLE_ALONG};
use crate::deadline::Deadline;
use crate::height_map::{HeightMap, Profile};
use crate::load_book::{weight_of, LoadBook};
use crate::lookahead::Lookahead;
use crate::orient::Orientation;
pub use crate::params::CARRY_CLEARANCE;
use crate::params::{PlaceParams, CLEARANCE};
use crate::spot::Candidate;
use crate::verify::{self, Verdict};
use cell_world::cell::Cell;
use rapier3d::math::{Pose, Real, Vector};
use std::sync::Arc;

/// A chosen place.
#[derive(Debug, Clone)]
pub struct Placement {
    /// Body pose of the object at release, in the world.
    pub pose: Pose,
    pub orientation: Orientation,
    /// Height (box frame) of its lowest point and of its top when resting.
    pub base: f64,
    pub top: f64,
    /// Objects it rests on, with the share of its weight each carries.
    pub supports: Vec<(usize, f64)>,
    /// Fragile objects this placement is expected to overload (estimate), if no safe place existed.
    pub overloads: Vec<usize>,
    /// The drop test, when one was made.
    pub verdict: Option<Verdict>,
    /// Box-frame height its bottom must clear when carried out from the base to above the
    /// place: the rim, what stands between the arm's wall and the place and within 1 cm of it,
    /// plus [`CARRY_CLEARANCE`].
    pub carry_bottom: f64,
    /// With `yield_to_displaced`: objects still on the table that have a place now but none
    /// after this one, when every candidate the lookahead compared took some object's last
    /// place (those of the one taking the least) and this object would still have a safe place
    /// after the first of them; else empty.
    pub displaces: Vec<usize>,
}

/// The TCP above the place while object `obj` is carried in: `tcp` (the TCP at its release,
/// the object at body pose `pose`) raised until the object's bottom is at `carry_bottom` (box
/// frame).
pub fn carried_above(cell: &Cell, obj: usize, pose: &Pose, tcp: &Pose, carry_bottom: f64) -> Pose {
    let o = &cell.objects[obj];
    let local = cell.box_frame.inv_mul(&(*pose * o.shape_local));
    let release_bottom = o.shape.compute_aabb(&local).mins.z as f64;
    Pose::from_parts(
        tcp.translation + Vector::new(0.0, 0.0, (carry_bottom - release_bottom) as Real),
        tcp.rotation,
    )
}

/// The placement search of one episode: parameters and each object's profiles (they depend only
/// on its shape, so they are sampled once).
pub struct PlacementSearch {
    pub params: PlaceParams,
    profiles: ProfileCache,
    /// Places objects fell out of (object, body pose in the box frame): not taken again, in any
    /// orientation.
    fell_from: Vec<(usize, Pose)>,
    /// When [`PlacementSearch::choose`] must answer: the lookahead stops at
    /// [`crate::LOOKAHEAD_SHARE`] of the time, the drop tests at the deadline.
    deadline: Deadline,
}

impl PlacementSearch {
    pub fn new(params: PlaceParams) -> PlacementSearch {
        PlacementSearch {
            params,
            profiles: ProfileCache::default(),
            fell_from: Vec::new(),
            deadline: Deadline::none(),
        }
    }

    /// Searches from now on end by `deadline`: with the best place tested by then, or
    /// [`Cause::Deadline`].
    pub fn set_deadline(&mut self, deadline: Deadline) {
        self.deadline = deadline;
    }

    /// Object `obj` fell out of the box from its placement at world body pose `pose`: that
    /// place (within 2 cm) is not chosen for it again.
    pub fn fell_from(&mut self, cell: &Cell, obj: usize, pose: Pose) {
        self.fell_from.push((obj, cell.box_frame.inv_mul(&pose)));
    }

    fn profiles(&mut self, cell: &Cell, obj: usize) -> Arc<[Profile]> {
        self.profiles.of(cell, obj)
    }

    /// Gives object `obj` the profiles [`profiles_of`] makes for it (sampled before, for an
    /// object of the same shape resting the same way on the table).
    pub fn set_profiles(&mut self, obj: usize, profiles: Arc<[Profile]>) {
        self.profiles.set(obj, profiles);
    }

    /// Chooses where object `obj` goes, given the objects already in the box. `Err` says why
    /// nothing fits.
    pub fn choose(
        &mut self,
        cell: &Cell,
        obj: usize,
        placed: &[usize],
        book: &LoadBook,
        search: Search,
    ) -> Result<Placement, NoPlace> {
        let params = self.params.clone();
        let profiles = self.profiles(cell, obj);
        let o = &cell.objects[obj];
        if profiles.is_empty() {
            return Err(NoPlace {
                reason: format!(
                    "{} cannot be grasped from the top in any pose (wider than the jaws open)",
                    o.id
                ),
                cause: Cause::NoPose,
            });
        }
        let map = HeightMap::measure(cell, placed);
        let (candidates, fits_footprint, rejections) =
            candidates(cell, obj, &profiles, &map, book, &params, search, {
                people_along(placed.len() as f64 / cell.objects.len().max(1) as f64)
            });
        if candidates.is_empty() {
            log::debug!("{}: no candidate\n{}", cell.objects[obj].id, map.ascii());
            return Err(NoPlace {
                reason: if fits_footprint {
                    format!("no room left in the box for {} (box full)", o.id)
                } else {
                    format!("{} does not fit in the box", o.id)
                },
                cause: rejections.cause(),
            });
        }
        let place = |c: &Candidate, pose: Pose, verdict: Option<Verdict>| {
            let p = &profiles[c.orientation];
            Placement {
                pose,
                orientation: Orientation {
                    rest: p.rest,
                    yaw: p.yaw,
                    turned: p.rest.angle_between(o.rest) > 1e-3,
                },
                base: c.base,
                top: c.top,
                supports: c.supports.clone(),
                overloads: c.overloads.clone(),
                verdict,
                carry_bottom: c.carry_bottom,
                displaces: Vec::new(),
            }
        };
        if search == Search::Any {
            let c = &candidates[0];
            let pose = candidate_pose(cell, &profiles[c.orientation], c.x, c.y, c.base);
            return Ok(place(c, pose, None));
        }
        let (candidates, displaces) = if params.lookahead {
            let mut lookahead = Lookahead {
                cache: &mut self.profiles,
                params: &self.params,
                deadline: &self.deadline,
            };
            lookahead.by_last_places(cell, obj, placed, &profiles, &map, book, candidates)
        } else {
            (candidates, Vec::new())
        };
        let place = |c: &Candidate, pose: Pose, verdict: Option<Verdict>| Placement {
            displaces: displaces.clone(),
            ..place(c, pose, verdict)
        };
        self.first_that_holds(cell, obj, placed, &profiles, &candidates, &place)
    }

    /// The first of `candidates` that holds: dropped in turn (those the object fell from
    /// before skipped, at most `verify_budget` drops) until one is accepted; when every drop
    /// fails, the first that stayed in the box, did no harm and ended on nothing fragile its
    /// weight could overload.
    fn first_that_holds(
        &self,
        cell: &Cell,
        obj: usize,
        placed: &[usize],
        profiles: &[Profile],
        candidates: &[Candidate],
        place: &dyn Fn(&Candidate, Pose, Option<Verdict>) -> Placement,
    ) -> Result<Placement, NoPlace> {
        let params = &self.params;
        let o = &cell.objects[obj];
        let mut drops = 0;
        // Where it fell from before counts as a failed drop.
        let mut failed: Vec<(usize, f64, f64)> = self
            .fell_from
            .iter()
            .filter(|(o, _)| *o == obj)
            .flat_map(|(_, at)| {
                (0..profiles.len()).map(|k| (k, at.translation.x as f64, at.translation.y as f64))
            })
            .collect();
        let mut drop_tests = verify::Drops::new(cell, obj, placed, params);
        let mut fallback: Option<Placement> = None;
        let weight = weight_of(cell, obj);
        let mut late = false;
        for c in candidates.iter().take(200) {
            if self.deadline.passed() {
                late = true;
                break;
            }
            let near = |f: &&(usize, f64, f64)| {
                f.0 == c.orientation && (f.1 - c.x).abs() < 0.02 && (f.2 - c.y).abs() < 0.02
            };
            if failed.iter().any(|f| near(&f)) {
                continue;
            }
            let Some(pose) = (0..4).find_map(|lift| {
                let z = c.base + CLEARANCE + 0.003 * lift as f64;
                let pose = candidate_pose(cell, &profiles[c.orientation], c.x, c.y, z);
                (!intersects(cell, obj, &pose, placed)).then_some(pose)
            }) else {
                continue;
            };
            if !params.verify || !c.check {
                return Ok(place(c, pose, None));
            }
            if drops >= params.verify_budget {
                continue;
            }
            drops += 1;
            let verdict = drop_tests.test(&pose);
            log::debug!(
                "{}: drop at ({:.3}, {:.3}) base {:.3}: {verdict:?}",
                o.id,
                c.x,
                c.y,
                c.base
            );
            if verdict.accepted(params) {
                return Ok(place(c, pose, Some(verdict)));
            }
            failed.push((c.orientation, c.x, c.y));
            // A fallback does not come to rest where it was released: it must not end on
            // anything fragile that its weight could overload as it goes on moving.
            if fallback.is_none() && verdict.fallback(weight) {
                fallback = Some(place(c, pose, Some(verdict)));
            }
        }
        fallback.ok_or_else(|| match late {
            true => NoPlace {
                reason: format!("no place for {} passed its drop test in time", o.id),
                cause: Cause::Deadline,
            },
            false => NoPlace {
                reason: format!("no stable place left in the box for {} (box full)", o.id),
                cause: if drops > 0 {
                    Cause::Drop
                } else {
                    Cause::Overlap
                },
            },
        })
    }
}

/// Records a placement in the load book.
pub fn commit(book: &mut LoadBook, cell: &Cell, obj: usize, placement: &Placement) {
    book.commit(obj, placement.supports.clone(), weight_of(cell, obj));
}

/// Takes a placement's record out of the load book: object `obj` has left the box.
pub fn uncommit(book: &mut LoadBook, cell: &Cell, obj: usize) {
    book.remove(obj, weight_of(cell, obj));
}

/// Least distance (m) a released object keeps from the objects and walls around it: the grid
/// places a footprint up to a cell off its true edge, and a held object that brushes a neighbour
/// on the way down pushes it.
pub const SIDE_CLEARANCE: f64 = 0.002;

/// parry3d check of object `obj` at body pose `pose` against the placed objects and the box:
/// true when it comes closer than [`SIDE_CLEARANCE`] to any.
pub fn intersects(cell: &Cell, obj: usize, pose: &Pose, placed: &[usize]) -> bool {
    let o = &cell.objects[obj];
    let shape_pose = *pose * o.shape_local;
    let hit = |p2: &Pose, s2: &dyn rapier3d::parry::shape::Shape| {
        parry3d::query::distance(&shape_pose, o.shape.as_ref(), p2, s2)
            .map(|d| (d.distance as f64) < SIDE_CLEARANCE)
            .unwrap_or(true)
    };
    placed
        .iter()
        .any(|&i| hit(&cell.shape_pose(i), cell.objects[i].shape.as_ref()))
        || cell.box_colliders.iter().any(|&c| {
            let col = &cell.world.colliders[c];
            hit(col.position(), col.shape())
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use cell_world::cell::{Cell, CellConfig};

    #[test]
    fn height_map_sees_an_object_top() {
        let catalog = catalog::Catalog::builtin();
        let mut c = Cell::new(
            &CellConfig::default(),
            &catalog,
            &["006 mustard bottle".to_string()],
        )
        .expect("cell");
        let (mins, maxs) = c.objects[0].aabb_at(0.0);
        let pose =
            c.box_frame * Pose::from_parts(Vector::new(0.0, 0.0, -mins.z), c.objects[0].rest);
        c.world.bodies[c.objects[0].body].set_position(pose, true);
        c.world.step();
        let map = HeightMap::measure(&c, &[0]);
        let top = map.height.iter().cloned().fold(0.0, f64::max);
        assert!(
            (top - (maxs.z - mins.z) as f64).abs() < 0.003,
            "top {top} vs {}",
            maxs.z - mins.z
        );
    }

    /// The table is BoxED's: recomputed from the dataset when it is there.
    #[test]
    fn people_along_is_the_median_of_boxed_place_positions_by_tenth_of_the_order() {
        let Some(dir) = boxed::dataset::shared_for_tests() else {
            return;
        };
        let scenes =
            boxed::dataset::load_dataset(&dir, Default::default()).expect("the BoxED dataset");
        let mut tenths: Vec<Vec<f64>> = vec![Vec::new(); 10];
        for scene in &scenes {
            let order = scene.order_indices();
            for (k, &i) in order.iter().enumerate() {
                let tenth = (10 * k / order.len()).min(9);
                tenths[tenth].push(scene.placements[i].place.translation[0]);
            }
        }
        for (t, mut xs) in tenths.into_iter().enumerate() {
            xs.sort_by(f64::total_cmp);
            let median = xs[xs.len() / 2];
            assert!(
                (median - PEOPLE_ALONG[t]).abs() < 0.015,
                "tenth {t}: median {median:.3} against {}",
                PEOPLE_ALONG[t]
            );
        }
    }

    #[test]
    fn the_first_object_goes_into_the_far_left_corner() {
        let catalog = catalog::Catalog::builtin();
        let c = Cell::new(
            &CellConfig::default(),
            &catalog,
            &["008 pudding box".to_string()],
        )
        .expect("cell");
        let mut placer = PlacementSearch::new(PlaceParams::default());
        let p = placer
            .choose(&c, 0, &[], &LoadBook::default(), Search::Best)
            .expect("an empty box has room");
        let local = c.box_frame.inv_mul(&p.pose);
        let (hx, hy, _) = c.box_inner();
        // Far (+x) and left (+y): within a finger's clearance of both walls (a low box: the arm
        // reaches the far end).
        let aabb = c.objects[0]
            .shape
            .compute_aabb(&(local * c.objects[0].shape_local));
        assert!(hx - aabb.maxs.x as f64 <= 0.025, "far side {:?}", aabb);
        assert!(hy - aabb.maxs.y as f64 <= 0.025, "left side {:?}", aabb);
        assert!(p.base.abs() < 1e-9);
    }
}
