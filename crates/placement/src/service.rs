//! `/place_object` as a function: where and how to put an object in the box, from a request that
//! says everything the answer depends on.
//!
//! [`Placer::answer`] rebuilds the box from the request ([`crate::rebuild`]: the catalog's shapes
//! or the BoxED mesh hulls, each content at its pose, settled for [`SETTLE`] s so contacts and
//! loads are the pile's own), runs the placement search ([`crate::search`]) and answers with the
//! release pose, the predicted settled pose, the grasp, the approach and what the drop test saw.
//! Nothing is kept between requests but caches of what depends on shapes alone (mesh hulls and
//! the objects' underside profiles), so the same request gives the same answer, bit for bit, on
//! any placer, after any restart.

use crate::deadline::Deadline;
use crate::height_map::Profile;
use crate::params::PlaceParams;
use crate::rebuild::{self, Rebuilt, Shapes};
pub use crate::request::*;
use crate::search::{self, Placement, Search};
use arm_motion::grasp;
use catalog::Catalog;
use cell_world::cell::{Cell, CellConfig, CellError};
use cell_world::convert::{self, FramePose};
use cell_world::reach::{self, TURN_RADIUS};
use rapier3d::math::{Pose, Real, Rotation, Vector};
use rapier3d::prelude::SharedShape;
use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::Arc;

/// How the object is held: the tool-centre point's pose in the object's body frame (pointing
/// down, the jaws across its narrower side) and each finger's opening when closed on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grasp {
    pub tcp_in_object: FramePose,
    pub finger_opening: f64,
}

/// What the drop test saw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DropSeen {
    /// How far (m) the object moved from its release pose and how much it turned (rad).
    pub moved: f64,
    pub tilt: f64,
    /// The highest peak load on a fragile object in the box, as a share of its limit.
    pub peak_share: f64,
}

/// Where and how to put the object. Poses are in the request's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Place {
    /// Body pose at release, a few millimetres above its resting height.
    pub release: FramePose,
    /// Where it is expected to settle (the drop test's end; the release pose when none was made).
    pub settled: FramePose,
    /// Its resting pose before the yaw, relative to the catalog's upright (quaternion).
    pub resting: [f64; 4],
    /// Its yaw (rad) in the box frame.
    pub yaw: f64,
    /// The resting pose differs from the one it has now: it must be regrasped.
    pub regrasp: bool,
    /// Its body axis pointing up at the place: `+x`, `-x`, `+y`, `-y`, `+z` (upright) or `-z`.
    pub face_up: String,
    /// The grasp in the resting pose at the place.
    pub grasp: Grasp,
    /// Tool-centre-point waypoints the reach check assumed: at [`TURN_RADIUS`] from the base
    /// axis on the place's bearing, above the place, at release; carried at `carry_bottom`.
    pub approach: Vec<FramePose>,
    /// Box-frame height (m) the object's bottom clears while carried in along the bearing.
    pub carry_bottom: f64,
    /// How far (m) its top stands above the rim once resting (negative: below).
    pub top_above_rim: f64,
    pub below_rim: bool,
    pub drop: Option<DropSeen>,
    /// Indices into `to_come` of the objects whose last place this one takes (empty unless
    /// the placer yields to them, `PlaceParams::yield_to_displaced`).
    pub displaces: Vec<usize>,
}

pub use crate::search::NoPlace;

/// A place, or none now: the check that stopped the best candidates, and why for people.
pub type PlaceAnswer = Result<Place, NoPlace>;

/// A catalog name and the bits of a resting pose on the table: what an object's profiles depend on.
type ShapeAtRest = (String, [u32; 4]);

/// A placer: the catalog, the cell's geometry and the search's parameters, and caches of what
/// depends on shapes alone.
pub struct Placer {
    catalog: Catalog,
    config: CellConfig,
    params: PlaceParams,
    template: Cell,
    shapes: String,
    hulls: RefCell<HashMap<String, Option<SharedShape>>>,
    profiles: RefCell<HashMap<ShapeAtRest, Arc<[Profile]>>>,
}

impl Placer {
    /// A placer for the cell `config` describes (its URDF, its mesh folder), searching with
    /// `params`.
    pub fn new(
        catalog: Catalog,
        config: CellConfig,
        params: PlaceParams,
    ) -> Result<Placer, CellError> {
        let template = Cell::empty(&config, &catalog)?;
        let shapes = template.shapes.clone();
        Ok(Placer {
            catalog,
            config,
            params,
            template,
            shapes,
            hulls: RefCell::new(HashMap::new()),
            profiles: RefCell::new(HashMap::new()),
        })
    }

    pub fn params(&self) -> &PlaceParams {
        &self.params
    }

    pub fn catalog(&self) -> &Catalog {
        &self.catalog
    }

    pub fn config(&self) -> &CellConfig {
        &self.config
    }

    /// The shapes it packs ([`cell_world::cell::shape_set`]).
    pub fn shapes(&self) -> &str {
        &self.shapes
    }

    /// The answer to `request` (by its deadline, if it says one), or why it is refused.
    pub fn answer(&self, request: &PlaceRequest) -> Result<PlaceAnswer, RequestError> {
        let deadline = match request.deadline {
            Some(s) => Deadline::after(deadline_of(s)?),
            None => Deadline::none(),
        };
        self.answer_by(request, deadline)
    }

    /// The answer to `request` by `deadline` (the request's own is not looked at), or why it is
    /// refused.
    pub fn answer_by(
        &self,
        request: &PlaceRequest,
        deadline: Deadline,
    ) -> Result<PlaceAnswer, RequestError> {
        if let Some(caller) = request.shapes.as_ref().filter(|s| **s != self.shapes) {
            return Err(RequestError::Shapes {
                caller: caller.clone(),
                placer: self.shapes.clone(),
            });
        }
        let params = self.params_for(request)?;
        let rebuilt = rebuild::rebuild(self, request)?;
        let Rebuilt {
            cell,
            object,
            placed,
            avoid,
        } = &rebuilt;
        let mut search_placer = search::PlacementSearch::new(params.clone());
        search_placer.set_deadline(deadline);
        // Only what is still to place: a settled object's resting pose is new at every request,
        // and the search never asks for its profiles.
        for i in (0..cell.objects.len()).filter(|i| !placed.contains(i)) {
            search_placer.set_profiles(i, self.profiles(cell, i));
        }
        for at in avoid {
            search_placer.fell_from(cell, *object, *at);
        }
        let (book, search) = if request.quick {
            (crate::LoadBook::default(), Search::Any)
        } else {
            (crate::LoadBook::from_contacts(cell, placed), Search::Best)
        };
        Ok(
            match search_placer.choose(cell, *object, placed, &book, search) {
                Ok(p) => Ok(self.place_of(&rebuilt, request, &p, &params)),
                Err(no) => Err(no),
            },
        )
    }

    fn params_for(&self, request: &PlaceRequest) -> Result<PlaceParams, RequestError> {
        let mut params = self.params.clone();
        if let Some(m) = request.max_above_rim {
            if !(0.0..=0.5).contains(&m) {
                return Err(RequestError::MaxAboveRim(m));
            }
            params.max_above_rim = m;
        }
        if let Some(n) = request.drop_tests {
            params.verify_budget = n;
            params.verify = n > 0;
        }
        Ok(params)
    }

    /// Object `i`'s profiles, sampled once per shape and resting pose on the table.
    fn profiles(&self, cell: &Cell, i: usize) -> Arc<[Profile]> {
        let o = &cell.objects[i];
        let key = (o.spec.name.clone(), o.rest.to_array().map(f32::to_bits));
        self.profiles
            .borrow_mut()
            .entry(key)
            .or_insert_with(|| search::profiles_of(cell, i).into())
            .clone()
    }

    fn place_of(
        &self,
        rebuilt: &Rebuilt,
        request: &PlaceRequest,
        p: &Placement,
        params: &PlaceParams,
    ) -> Place {
        let cell = &rebuilt.cell;
        let o = &cell.objects[rebuilt.object];
        let out = |pose: &Pose| rebuild::to_frame(cell, request.frame, pose);
        let world_yaw = convert::yaw(cell.box_frame.rotation) + p.orientation.yaw;
        let (object_in_tcp, opening) = grasp::hold_in(o, p.orientation.rest, world_yaw, 0.0);
        let tcp = p.pose * object_in_tcp.inverse();
        let above = search::carried_above(cell, rebuilt.object, &p.pose, &tcp, p.carry_bottom);
        let axis = cell.arm.mount.translation;
        let turn = Pose::from_parts(
            reach::at_radius(axis, tcp.translation, TURN_RADIUS, above.translation.z),
            tcp.rotation,
        );
        let up = p.pose.rotation.inverse() * Vector::Z;
        let top_above_rim = p.top - cell.box_inner().2;
        Place {
            release: out(&p.pose),
            settled: out(&p.verdict.map_or(p.pose, |v| v.settled)),
            resting: p.orientation.rest.to_array().map(f64::from),
            yaw: p.orientation.yaw,
            regrasp: p.orientation.turned,
            face_up: face_up(up).to_string(),
            grasp: Grasp {
                tcp_in_object: convert::frame_pose(&object_in_tcp.inverse()),
                finger_opening: opening,
            },
            approach: vec![out(&turn), out(&above), out(&tcp)],
            carry_bottom: p.carry_bottom,
            top_above_rim,
            below_rim: top_above_rim <= cell_world::box_fit::RIM_TOLERANCE
                && top_above_rim <= params.max_above_rim,
            drop: p.verdict.map(|v| DropSeen {
                moved: v.moved,
                tilt: v.tilt,
                peak_share: v.peak_share,
            }),
            displaces: p
                .displaces
                .iter()
                .filter_map(|&j| rebuilt.to_come_index(j))
                .collect(),
        }
    }
}

impl Shapes for Placer {
    fn empty_cell(&self) -> Cell {
        self.template.fork()
    }

    fn catalog(&self) -> &Catalog {
        &self.catalog
    }

    /// The catalog, for the rebuild.
    fn lookup(&self, name: &str) -> Result<&catalog::ObjectSpec, RequestError> {
        self.catalog
            .lookup(name)
            .ok_or_else(|| RequestError::UnknownObject {
                name: name.to_string(),
                closest: self.catalog.closest(name).map(|s| s.name.clone()),
            })
    }

    /// The shape of `spec`: its mesh hull when the cell packs hulls and it has one.
    fn hull(&self, spec: &catalog::ObjectSpec) -> Option<SharedShape> {
        let dir = self.config.mesh_dir.as_deref()?;
        self.hulls
            .borrow_mut()
            .entry(spec.name.clone())
            .or_insert_with(|| cell_world::cell::hull_from_mesh(dir, spec))
            .clone()
    }
}

/// The body axis nearest to pointing up, for a direction `up` in the body frame.
fn face_up(up: Vector) -> &'static str {
    let names = [
        (Vector::X, "+x"),
        (Vector::NEG_X, "-x"),
        (Vector::Y, "+y"),
        (Vector::NEG_Y, "-y"),
        (Vector::Z, "+z"),
        (Vector::NEG_Z, "-z"),
    ];
    names
        .iter()
        .max_by(|a, b| a.0.dot(up).total_cmp(&b.0.dot(up)))
        .map_or("+z", |&(_, n)| n)
}

/// The resting pose of a [`Place`] as a rotation.
pub fn resting_rotation(place: &Place) -> Rotation {
    let [x, y, z, w] = place.resting.map(|v| v as Real);
    Rotation::from_xyzw(x, y, z, w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Cause;

    fn placer() -> Placer {
        Placer::new(
            Catalog::builtin(),
            CellConfig::default(),
            PlaceParams::default(),
        )
        .expect("the built-in cell")
    }

    /// `name` upright at box-frame (x, y) on the floor (its catalog bounding box's centre at half
    /// its height), or on the table far from the box.
    fn upright(name: &str, x: f64, y: f64, z: f64) -> Item {
        Item {
            name: name.into(),
            pose: FramePose {
                position: [x, y, z],
                orientation: [0.0, 0.0, 0.0, 1.0],
            },
        }
    }

    fn request(object: &str, contents: Vec<Item>) -> PlaceRequest {
        PlaceRequest {
            contents,
            to_come: vec![upright("013 apple", 0.2, -0.45, 0.0)],
            ..PlaceRequest::new(upright(object, 0.0, -0.45, -0.0), Frame::Box)
        }
    }

    fn can_at(x: f64, y: f64) -> Item {
        // The tuna can is 3.3 cm tall: its centre 1.65 cm over the floor.
        upright("007 tuna fish can", x, y, 0.0165)
    }

    #[test]
    fn a_can_goes_inside_the_box_below_the_rim_with_a_grasp_and_an_approach() {
        let p = placer();
        let answer = p.answer(&request("005 tomato soup can", vec![can_at(0.1, 0.05)]));
        let place = answer.expect("a good request").expect("a place");
        let [x, y, z] = place.release.position;
        assert!(x.abs() < 0.173 && y.abs() < 0.114 && z > 0.0, "{place:?}");
        assert!(place.below_rim && place.top_above_rim < 0.0, "{place:?}");
        assert_eq!(place.approach.len(), 3);
        assert!(place.grasp.finger_opening > 0.0);
        // Not where the can stands.
        assert!((x - 0.1).hypot(y - 0.05) > 0.05, "{place:?}");
    }

    #[test]
    fn the_same_request_twice_gives_the_same_answer_bit_for_bit() {
        let contents = vec![can_at(0.1, 0.05), can_at(-0.1, -0.05)];
        let r = request("008 pudding box", contents);
        let (a, b) = (placer().answer(&r), placer().answer(&r));
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
        let p = placer();
        assert_eq!(format!("{:?}", p.answer(&r)), format!("{:?}", p.answer(&r)));
    }

    #[test]
    fn bad_requests_are_refused_with_the_reason() {
        let p = placer();
        let err = |r: &PlaceRequest| p.answer(r).expect_err("refused").to_string();
        let unknown = request("999 anvil", vec![]);
        assert!(err(&unknown).contains("999 anvil"), "{}", err(&unknown));
        let mut nan = request("013 apple", vec![can_at(0.0, 0.0)]);
        nan.contents[0].pose.position[0] = f64::NAN;
        assert!(err(&nan).contains("not a finite pose"), "{}", err(&nan));
        let mut not_unit = request("013 apple", vec![]);
        not_unit.object.pose.orientation = [0.0, 0.0, 0.0, 2.0];
        assert!(err(&not_unit).contains("unit quaternion"));
        let outside = request("013 apple", vec![can_at(0.5, 0.0)]);
        assert!(
            err(&outside).contains("outside the box"),
            "{}",
            err(&outside)
        );
        let cracker = || upright("003 cracker box", 0.0, 0.0, 0.107);
        let overlap = request("013 apple", vec![cracker(), cracker()]);
        assert!(err(&overlap).contains("overlap"), "{}", err(&overlap));
        let mut many = request("013 apple", vec![]);
        many.to_come = vec![upright("013 apple", 0.2, -0.45, 0.0); 500];
        assert!(err(&many).contains("at most 100"), "{}", err(&many));
        let mut high = request("013 apple", vec![]);
        high.max_above_rim = Some(f64::NAN);
        assert!(err(&high).contains("max_above_rim"));
        assert!(Frame::parse("map").is_err());
    }

    #[test]
    fn a_full_box_answers_no_room_with_the_check_that_stopped_it() {
        // Four layers of tuna cans, 4 x 2 each: an apple on top stands over the rim, and the
        // 5.6 cm left beside them is too narrow for it.
        let mut contents = Vec::new();
        for layer in 0..4 {
            for i in 0..4 {
                for j in 0..2 {
                    let (x, y) = (-0.129 + 0.086 * i as f64, -0.043 + 0.086 * j as f64);
                    contents.push(upright(
                        "007 tuna fish can",
                        x,
                        y,
                        0.017 + 0.034 * layer as f64,
                    ));
                }
            }
        }
        let mut r = request("013 apple", contents);
        r.max_above_rim = Some(0.0);
        let no = p_answer(&r).expect_err("no room");
        assert_eq!(no.cause, Cause::TooHigh, "{no:?}");
        assert!(no.reason.contains("box full"), "{no:?}");
    }

    #[test]
    fn a_request_packing_other_shapes_is_refused_naming_both() {
        let mut r = request("013 apple", vec![can_at(0.1, 0.05)]);
        r.shapes = Some("hulls of 80 meshes 0123456789abcdef".into());
        let err = placer().answer(&r).expect_err("refused").to_string();
        assert!(
            err.contains("hulls of 80 meshes 0123456789abcdef") && err.contains("primitives"),
            "{err}"
        );
        r.shapes = Some("primitives".into());
        assert!(p_answer(&r).is_ok());
    }

    #[test]
    fn past_its_deadline_a_search_answers_no_place_in_time_and_a_quick_one_still_places() {
        let mut r = request("008 pudding box", vec![can_at(0.1, 0.05)]);
        r.deadline = Some(0.0);
        let no = p_answer(&r).expect_err("no place in time");
        assert_eq!(no.cause, Cause::Deadline, "{no:?}");
        assert!(no.reason.contains("in time"), "{no:?}");
        r.quick = true;
        assert!(p_answer(&r).is_ok());
        r.deadline = Some(-1.0);
        assert!(placer().answer(&r).is_err());
        // Never reached: the same answer as without one, bit for bit.
        let mut slow = request("008 pudding box", vec![can_at(0.1, 0.05)]);
        slow.deadline = Some(3600.0);
        let none = request("008 pudding box", vec![can_at(0.1, 0.05)]);
        assert_eq!(
            format!("{:?}", p_answer(&slow)),
            format!("{:?}", p_answer(&none))
        );
    }

    fn p_answer(r: &PlaceRequest) -> PlaceAnswer {
        placer().answer(r).expect("a good request")
    }
}
