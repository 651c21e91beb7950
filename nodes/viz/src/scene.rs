//! The scene as markers: the box, the table and every object of the current order, each drawn in
//! its own `/tf` frame (`frame_locked`, so RViz and Foxglove move it with `/tf` and nothing is
//! re-sent while the arm works), and a text above the box with the order, its state and what is
//! being picked.
//!
//! [`Scene::handle`] is the whole logic: an input in (a packing sequence, a status, a placement,
//! a `/tf` message), the full [`MarkerArray`] out when what is drawn changed. Every array starts
//! with DELETEALL, so it replaces the previous one whole and a latched last array is the scene.
//!
//! Objects are named as the arm simulation names them: the k-th copy of an item in the sequence
//! is `<catalog name> #k`, on `/tf` made tf2-safe (`004 sugar box #2` -> `004_sugar_box_2`, see
//! [`tf_frame_id`]). Marker ids are the object's position in the sequence (stable for the order);
//! colours follow the catalog entry, so an item has the same colour in every order. What is being
//! picked is read from `/tf`: the object of the order that moved most since the last message, if
//! it moved more than [`MOVING`] (the arm carries it; settling objects move less).

use catalog::{Catalog, Shape};
use packing_msgs::builtin_interfaces::{Duration, Time};
use packing_msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use packing_msgs::msg::{OrderStatus, PackingSequence, PlacementResult};
use packing_msgs::std_msgs::{ColorRGBA, Header};
use packing_msgs::tf2_msgs::TFMessage;
use packing_msgs::visualization_msgs::{Marker, MarkerArray};
use std::collections::HashMap;

/// Movement (m) between two `/tf` messages above which an object is being carried (at 50 Hz of
/// simulated time: 0.15 m/s).
pub const MOVING: f64 = 0.003;
/// The table top as `urdf/cell.urdf` draws it (x, y, thickness), below the `table` frame.
pub const TABLE_TOP: [f64; 3] = [1.6, 1.6, 0.05];
/// Height of the status text above the box floor (m), and of its letters.
pub const TEXT_HEIGHT: f64 = 0.45;
pub const LETTER_HEIGHT: f64 = 0.035;

/// What the scene reacts to.
#[derive(Debug, Clone)]
pub enum Input {
    Sequence(PackingSequence),
    Status(OrderStatus),
    Placement(PlacementResult),
    Tf(TFMessage),
}

/// One object of the current order.
#[derive(Debug, Clone)]
struct Object {
    /// `004 sugar box #2`.
    id: String,
    /// Its `/tf` frame.
    frame: String,
    marker: Marker,
    last_position: Option<[f64; 3]>,
    picked: bool,
}

#[derive(Debug, Clone, Default)]
struct Order {
    id: String,
    state: String,
    reason: String,
    objects: Vec<Object>,
    /// Index into `objects` of the one being carried (or last carried).
    picking: Option<usize>,
    /// Whether each placed object is in the box, by packing index (the last word at an index).
    in_box: std::collections::BTreeMap<u32, bool>,
    /// Items of the sequence not in the catalog (not drawn).
    unknown: Vec<String>,
}

/// The scene of the cell: see the module doc.
pub struct Scene {
    catalog: Catalog,
    /// Hulls of BoxED meshes by catalog name (triangle lists in the object's frame), if given.
    meshes: HashMap<String, Vec<[f64; 3]>>,
    order: Option<Order>,
    by_frame: HashMap<String, usize>,
}

impl Scene {
    pub fn new(catalog: Catalog) -> Scene {
        Scene {
            catalog,
            meshes: HashMap::new(),
            order: None,
            by_frame: HashMap::new(),
        }
    }

    /// Objects with a mesh in this BoxED mesh folder are drawn as its hull (the shape the arm
    /// simulation collides with when it runs with the same `mesh_dir`), the others as
    /// primitives. Returns how many catalog objects have one.
    pub fn with_meshes(mut self, dir: &std::path::Path) -> (Scene, usize) {
        for spec in &self.catalog.objects {
            if let Some(triangles) = crate::mesh::hull_of(dir, spec) {
                self.meshes.insert(spec.name.clone(), triangles);
            }
        }
        let count = self.meshes.len();
        (self, count)
    }

    /// Takes one input; returns the whole new marker array if what is drawn changed.
    pub fn handle(&mut self, input: Input) -> Option<MarkerArray> {
        let changed = match input {
            Input::Sequence(sequence) => {
                self.start_order(&sequence);
                true
            }
            Input::Status(status) => self.status(&status),
            Input::Placement(placement) => self.placement(&placement),
            Input::Tf(tf) => self.tf(&tf),
        };
        changed.then(|| self.markers())
    }

    fn start_order(&mut self, sequence: &PackingSequence) {
        let mut copies: HashMap<String, usize> = HashMap::new();
        let mut order = Order {
            id: sequence.order_id.clone(),
            state: "PLANNED".into(),
            ..Order::default()
        };
        // The sequence and the statuses travel on different topics from different nodes: the
        // arm's EXECUTING may come before the planner's sequence. A state never goes back.
        if let Some(known) = self.order.as_ref().filter(|o| o.id == sequence.order_id) {
            if rank(&known.state) > rank(&order.state) {
                order.state = known.state.clone();
                order.reason = known.reason.clone();
            }
        }
        for item in &sequence.objects {
            let Some(spec) = self.catalog.lookup(item) else {
                order.unknown.push(item.clone());
                continue;
            };
            let index = self
                .catalog
                .objects
                .iter()
                .position(|o| o.name == spec.name)
                .unwrap_or_default();
            let k = copies.entry(spec.name.clone()).or_insert(0);
            *k += 1;
            let name = format!("{} #{k}", spec.name);
            let frame = tf_frame_id(&name);
            let colour = colour_of(index, self.catalog.objects.len());
            let id = order.objects.len() as i32;
            let marker = match self.meshes.get(&spec.name) {
                Some(triangles) => mesh_marker(&frame, id, triangles, colour),
                None => object_marker(&frame, id, spec.shape, spec.size, colour),
            };
            order.objects.push(Object {
                id: name,
                frame,
                marker,
                last_position: None,
                picked: false,
            });
        }
        self.by_frame = order
            .objects
            .iter()
            .enumerate()
            .map(|(i, o)| (o.frame.clone(), i))
            .collect();
        self.order = Some(order);
    }

    fn status(&mut self, status: &OrderStatus) -> bool {
        let state = OrderStatus::state_name(status.state);
        match &mut self.order {
            Some(order) if order.id == status.order_id => {
                if rank(state) < rank(&order.state) {
                    return false;
                }
                let changed = order.state != state || order.reason != status.reason;
                order.state = state.into();
                order.reason = status.reason.clone();
                changed
            }
            // A status of an order not (yet) sequenced: shown, with nothing to draw for it
            // (ACCEPTED comes before the sequence; REJECTED never has one).
            _ => {
                self.by_frame.clear();
                self.order = Some(Order {
                    id: status.order_id.clone(),
                    state: state.into(),
                    reason: status.reason.clone(),
                    ..Order::default()
                });
                true
            }
        }
    }

    fn placement(&mut self, placement: &PlacementResult) -> bool {
        match &mut self.order {
            Some(order) if order.id == placement.order_id => {
                order.in_box.insert(placement.index, placement.in_box);
                order.picking = None;
                true
            }
            _ => false,
        }
    }

    fn tf(&mut self, tf: &TFMessage) -> bool {
        let Some(order) = &mut self.order else {
            return false;
        };
        let mut fastest: Option<(usize, f64)> = None;
        for transform in &tf.transforms {
            let Some(&i) = self.by_frame.get(&transform.child_frame_id) else {
                continue;
            };
            let t = &transform.transform.translation;
            let now = [t.x, t.y, t.z];
            let object = &mut order.objects[i];
            if let Some(before) = object.last_position.replace(now) {
                let moved = distance(before, now);
                if moved > MOVING && fastest.is_none_or(|(_, m)| moved > m) {
                    fastest = Some((i, moved));
                }
            }
        }
        match fastest {
            Some((i, _)) if order.picking != Some(i) => {
                order.picking = Some(i);
                order.objects[i].picked = true;
                true
            }
            _ => false,
        }
    }

    /// The text above the box.
    pub fn text(&self) -> String {
        let Some(order) = &self.order else {
            return "waiting for an order".into();
        };
        let mut text = format!("order {}: {}", order.id, order.state);
        if !order.reason.is_empty() {
            text.push_str(&format!(" ({})", order.reason));
        }
        let total = order.objects.len();
        if !order.in_box.is_empty() {
            let in_box = order.in_box.values().filter(|&&b| b).count();
            text.push_str(&format!("\n{in_box} of {total} in the box"));
        } else if let Some(i) = order.picking {
            let picked = order.objects.iter().filter(|o| o.picked).count();
            text.push_str(&format!(
                "\npicking {} ({picked} of {total})",
                order.objects[i].id
            ));
        } else if total > 0 {
            let objects = if total == 1 { "object" } else { "objects" };
            text.push_str(&format!("\n{total} {objects} on the table"));
        }
        if !order.unknown.is_empty() {
            text.push_str(&format!(
                "\nnot in the catalog: {}",
                order.unknown.join(", ")
            ));
        }
        text
    }

    /// The `/tf` frames of the current order's objects, in sequence order.
    pub fn object_frames(&self) -> Vec<&str> {
        self.order
            .iter()
            .flat_map(|o| o.objects.iter().map(|o| o.frame.as_str()))
            .collect()
    }

    /// The whole scene: DELETEALL, the table, the box, the objects, the text.
    pub fn markers(&self) -> MarkerArray {
        let mut markers = vec![Marker {
            action: Marker::DELETEALL,
            ..Marker::default()
        }];
        markers.extend(self.fixed_markers());
        if let Some(order) = &self.order {
            markers.extend(order.objects.iter().map(|o| o.marker.clone()));
        }
        let mut text = base_marker("box", "status", 0, Marker::TEXT_VIEW_FACING);
        text.pose.position.z = TEXT_HEIGHT;
        text.scale.z = LETTER_HEIGHT;
        text.color = rgba(1.0, 1.0, 1.0, 1.0);
        text.text = self.text();
        markers.push(text);
        MarkerArray { markers }
    }

    /// The table top and the box (floor, four walls, the rim line), as `urdf/cell.urdf` draws
    /// them, sized from the catalog's box.
    fn fixed_markers(&self) -> Vec<Marker> {
        let mut table = base_marker("table", "table", 0, Marker::CUBE);
        table.pose.position.z = -TABLE_TOP[2] / 2.0;
        table.scale = vec3(TABLE_TOP);
        table.color = rgba(0.72, 0.58, 0.42, 1.0);

        let b = &self.catalog.box_spec;
        let [x, y, z] = b.inner;
        let (wall, floor) = (b.wall, b.floor);
        let cardboard = rgba(0.78, 0.65, 0.45, 0.55);
        let outer = [x + 2.0 * wall, y + 2.0 * wall];
        let wall_height = z + floor;
        let wall_z = (z - floor) / 2.0;
        let parts = [
            ([0.0, 0.0, -floor / 2.0], [outer[0], outer[1], floor]),
            (
                [0.0, (y + wall) / 2.0, wall_z],
                [outer[0], wall, wall_height],
            ),
            (
                [0.0, -(y + wall) / 2.0, wall_z],
                [outer[0], wall, wall_height],
            ),
            ([(x + wall) / 2.0, 0.0, wall_z], [wall, y, wall_height]),
            ([-(x + wall) / 2.0, 0.0, wall_z], [wall, y, wall_height]),
        ];
        let mut markers = vec![table];
        for (i, (at, size)) in parts.into_iter().enumerate() {
            let mut part = base_marker("box", "box", i as i32, Marker::CUBE);
            part.pose.position = point(at);
            part.scale = vec3(size);
            part.color = cardboard.clone();
            markers.push(part);
        }
        let mut rim = base_marker("box", "box_rim", 0, Marker::LINE_STRIP);
        rim.scale.x = 0.004;
        rim.color = rgba(0.9, 0.2, 0.1, 1.0);
        rim.points = [
            (1.0, 1.0),
            (1.0, -1.0),
            (-1.0, -1.0),
            (-1.0, 1.0),
            (1.0, 1.0),
        ]
        .iter()
        .map(|(sx, sy)| point([sx * x / 2.0, sy * y / 2.0, z]))
        .collect();
        markers.push(rim);
        markers
    }
}

/// The `/tf` frame of an object id, as the arm publishes it.
pub use packing_msgs::object_frame_id as tf_frame_id;

/// How far along an order a state is: a later status never gives way to an earlier one.
fn rank(state: &str) -> u8 {
    match state {
        "ACCEPTED" => 1,
        "PLANNED" => 2,
        "EXECUTING" => 3,
        "DONE" | "FAILED" | "REJECTED" => 4,
        _ => 0,
    }
}

/// An object drawn in its own frame: the catalog primitive of its upright bounding box, centred
/// on the frame's origin (the arm simulation's body pose is that box's centre).
fn object_marker(frame: &str, id: i32, shape: Shape, size: [f64; 3], color: ColorRGBA) -> Marker {
    let [x, y, z] = size;
    let (kind, scale, orientation) = match shape {
        Shape::Box => (Marker::CUBE, size, identity()),
        Shape::Cylinder => {
            let d = x.max(y);
            (Marker::CYLINDER, [d, d, z], identity())
        }
        Shape::Sphere => {
            let d = x.max(y).max(z);
            (Marker::SPHERE, [d, d, d], identity())
        }
        // A capsule along its longest side, drawn as a cylinder turned onto that side.
        Shape::Capsule => {
            let mut sides = [x, y, z];
            sides.sort_by(f64::total_cmp);
            let (d, length) = (sides[1], sides[2]);
            let h = std::f64::consts::FRAC_1_SQRT_2;
            let orientation = if length == x {
                Quaternion {
                    x: 0.0,
                    y: h,
                    z: 0.0,
                    w: h,
                }
            } else if length == y {
                Quaternion {
                    x: h,
                    y: 0.0,
                    z: 0.0,
                    w: h,
                }
            } else {
                identity()
            };
            (Marker::CYLINDER, [d, d, length], orientation)
        }
    };
    let mut marker = base_marker(frame, "objects", id, kind);
    marker.pose.orientation = orientation;
    marker.scale = vec3(scale);
    marker.color = color;
    marker
}

/// An object drawn as a triangle list in its own frame (scale 1: the points are metres).
fn mesh_marker(frame: &str, id: i32, triangles: &[[f64; 3]], color: ColorRGBA) -> Marker {
    let mut marker = base_marker(frame, "objects", id, Marker::TRIANGLE_LIST);
    marker.scale = vec3([1.0; 3]);
    marker.points = triangles.iter().map(|p| point(*p)).collect();
    marker.color = color;
    marker
}

/// An ADD marker in `frame`, frame-locked, lasting until replaced, at the frame's origin.
fn base_marker(frame: &str, ns: &str, id: i32, kind: i32) -> Marker {
    Marker {
        header: Header {
            stamp: Time::default(),
            frame_id: frame.into(),
        },
        ns: ns.into(),
        id,
        r#type: kind,
        action: Marker::ADD,
        pose: Pose {
            position: point([0.0; 3]),
            orientation: identity(),
        },
        lifetime: Duration::default(),
        frame_locked: true,
        ..Marker::default()
    }
}

/// A colour per catalog entry: hues spread around the circle, neighbours far apart.
pub fn colour_of(index: usize, count: usize) -> ColorRGBA {
    let count = count.max(1);
    // Stepping by a number coprime with count visits every hue once, alternating far apart.
    let step = (1..count)
        .rev()
        .find(|s| gcd(*s, count) == 1 && *s <= count / 2 + 1);
    let slot = (index * step.unwrap_or(1)) % count;
    let (r, g, b) = hsv(slot as f64 / count as f64, 0.65, 0.92);
    rgba(r, g, b, 1.0)
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// HSV to RGB, as the packed-box picture colours objects.
pub use box_picture::hsv;

fn rgba(r: f64, g: f64, b: f64, a: f64) -> ColorRGBA {
    ColorRGBA {
        r: r as f32,
        g: g as f32,
        b: b as f32,
        a: a as f32,
    }
}

fn identity() -> Quaternion {
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    }
}

fn point([x, y, z]: [f64; 3]) -> Point {
    Point { x, y, z }
}

fn vec3([x, y, z]: [f64; 3]) -> Vector3 {
    Vector3 { x, y, z }
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q) * (p - q))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use packing_msgs::geometry_msgs::{Transform, TransformStamped};

    fn sequence(id: &str, objects: &[&str]) -> Input {
        Input::Sequence(PackingSequence {
            order_id: id.into(),
            objects: objects.iter().map(|s| s.to_string()).collect(),
            ..PackingSequence::default()
        })
    }

    fn tf(frames: &[(&str, [f64; 3])]) -> Input {
        Input::Tf(TFMessage {
            transforms: frames
                .iter()
                .map(|(frame, [x, y, z])| TransformStamped {
                    child_frame_id: frame.to_string(),
                    transform: Transform {
                        translation: Vector3 {
                            x: *x,
                            y: *y,
                            z: *z,
                        },
                        rotation: identity(),
                    },
                    ..TransformStamped::default()
                })
                .collect(),
        })
    }

    fn objects(markers: &MarkerArray) -> Vec<&Marker> {
        markers
            .markers
            .iter()
            .filter(|m| m.ns == "objects")
            .collect()
    }

    #[test]
    fn frames_are_named_as_the_arm_simulation_names_them() {
        assert_eq!(tf_frame_id("004 sugar box #2"), "004_sugar_box_2");
        assert_eq!(tf_frame_id("003 cracker box #1"), "003_cracker_box_1");
        assert_eq!(tf_frame_id("  a--b # 3 "), "a_b_3");
    }

    #[test]
    fn every_object_of_the_order_is_drawn_in_its_own_frame_with_a_stable_id() {
        let mut scene = Scene::new(Catalog::builtin());
        let markers = scene
            .handle(sequence("o-1", &["004 sugar box", "apple", "sugar box"]))
            .unwrap();
        assert_eq!(markers.markers[0].action, Marker::DELETEALL);
        let drawn = objects(&markers);
        let frames: Vec<&str> = drawn.iter().map(|m| m.header.frame_id.as_str()).collect();
        assert_eq!(
            frames,
            ["004_sugar_box_1", "013_apple_1", "004_sugar_box_2"]
        );
        assert_eq!(scene.object_frames(), frames);
        assert_eq!(drawn.iter().map(|m| m.id).collect::<Vec<_>>(), [0, 1, 2]);
        assert!(drawn
            .iter()
            .all(|m| m.frame_locked && m.pose.orientation.w == 1.0));
        // A box is its bounding box, the apple a sphere; copies share their colour.
        assert_eq!(drawn[0].r#type, Marker::CUBE);
        assert_eq!((drawn[0].scale.x, drawn[0].scale.y), (0.049, 0.094));
        assert_eq!(drawn[1].r#type, Marker::SPHERE);
        assert_eq!(drawn[0].color, drawn[2].color);
        assert_ne!(drawn[0].color, drawn[1].color);
        // The same input again draws the same thing.
        let again = scene.handle(sequence("o-1", &["004 sugar box", "apple", "sugar box"]));
        assert_eq!(again.unwrap(), markers);
    }

    #[test]
    fn the_box_and_the_table_are_drawn_as_the_cell_urdf_has_them() {
        let scene = Scene::new(Catalog::builtin());
        let markers = scene.markers();
        let walls: Vec<&Marker> = markers.markers.iter().filter(|m| m.ns == "box").collect();
        assert_eq!(walls.len(), 5);
        // cell.urdf: floor 0.378 x 0.26 x 0.015 at z -0.0075; a wall 0.016 x 0.228 x 0.18 at
        // x 0.181, z 0.075; the table top 1.6 x 1.6 x 0.05.
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        let floor = walls[0];
        assert!(close(floor.scale.x, 0.378) && close(floor.scale.y, 0.26));
        assert!(close(floor.pose.position.z, -0.0075));
        let wall = walls[3];
        assert!(close(wall.pose.position.x, 0.181) && close(wall.pose.position.z, 0.075));
        assert!(close(wall.scale.z, 0.18) && close(wall.scale.y, 0.228));
        let urdf = crate::description::CELL_URDF;
        assert!(urdf.contains("<box size=\"0.378 0.26 0.015\"/>"));
        assert!(urdf
            .contains("<origin xyz=\"0.181 0 0.075\"/><geometry><box size=\"0.016 0.228 0.18\"/>"));
        assert!(urdf.contains("<box size=\"1.6 1.6 0.05\"/>"));
        let rim = markers.markers.iter().find(|m| m.ns == "box_rim").unwrap();
        assert_eq!(rim.points.len(), 5);
        assert!(rim.points.iter().all(|p| close(p.z, 0.165)));
        assert_eq!(scene.text(), "waiting for an order");
    }

    #[test]
    fn the_text_follows_the_order_from_plan_to_pick_to_box() {
        let mut scene = Scene::new(Catalog::builtin());
        let status = |state| {
            Input::Status(OrderStatus {
                order_id: "o-2".into(),
                state,
                ..OrderStatus::default()
            })
        };
        assert!(scene.handle(status(OrderStatus::ACCEPTED)).is_some());
        assert_eq!(scene.text(), "order o-2: ACCEPTED");
        scene.handle(sequence("o-2", &["apple", "lemon"]));
        assert_eq!(scene.text(), "order o-2: PLANNED\n2 objects on the table");
        assert!(scene.handle(status(OrderStatus::EXECUTING)).is_some());
        assert!(scene.handle(status(OrderStatus::EXECUTING)).is_none());

        // The first /tf only places things; then the lemon moves 1 cm, the apple 1 mm.
        let at_rest = [
            ("013_apple_1", [0.3, 0.2, 0.9]),
            ("014_lemon_1", [0.3, -0.2, 0.9]),
        ];
        assert!(scene.handle(tf(&at_rest)).is_none());
        let lifted = [
            ("013_apple_1", [0.3, 0.2, 0.901]),
            ("014_lemon_1", [0.3, -0.2, 0.91]),
        ];
        assert!(scene.handle(tf(&lifted)).is_some());
        assert_eq!(
            scene.text(),
            "order o-2: EXECUTING\npicking 014 lemon #1 (1 of 2)"
        );
        // Carried on: nothing new to draw.
        let carried = [
            ("013_apple_1", [0.3, 0.2, 0.901]),
            ("014_lemon_1", [0.3, -0.2, 0.95]),
        ];
        assert!(scene.handle(tf(&carried)).is_none());

        let placement = |index, object: &str, in_box| {
            Input::Placement(PlacementResult {
                order_id: "o-2".into(),
                object: object.into(),
                index,
                in_box,
                ..PlacementResult::default()
            })
        };
        scene.handle(status(OrderStatus::DONE));
        scene.handle(placement(0, "014 lemon", true));
        scene.handle(placement(1, "013 apple", true));
        // Sent again at its index: the apple was pushed out after it had settled.
        scene.handle(placement(1, "013 apple", false));
        assert_eq!(scene.text(), "order o-2: DONE\n1 of 2 in the box");
        // Another order's placement changes nothing.
        let mut other = placement(2, "013 apple", true);
        if let Input::Placement(p) = &mut other {
            p.order_id = "o-9".into();
        }
        assert!(scene.handle(other).is_none());
    }

    #[test]
    fn a_status_that_overtook_the_sequence_is_kept_and_states_never_go_back() {
        let mut scene = Scene::new(Catalog::builtin());
        let status = |state| {
            Input::Status(OrderStatus {
                order_id: "o-5".into(),
                state,
                ..OrderStatus::default()
            })
        };
        scene.handle(status(OrderStatus::ACCEPTED));
        scene.handle(status(OrderStatus::EXECUTING));
        scene.handle(sequence("o-5", &["apple"]));
        assert_eq!(scene.text(), "order o-5: EXECUTING\n1 object on the table");
        assert!(scene.handle(status(OrderStatus::PLANNED)).is_none());
        assert!(scene.text().starts_with("order o-5: EXECUTING"));
        scene.handle(status(OrderStatus::DONE));
        assert!(scene.text().starts_with("order o-5: DONE"));
    }

    #[test]
    fn a_rejected_order_replaces_the_scene_and_unknown_items_are_named() {
        let mut scene = Scene::new(Catalog::builtin());
        scene.handle(sequence("o-3", &["apple", "unobtainium"]));
        assert_eq!(scene.object_frames(), ["013_apple_1"]);
        assert!(scene.text().ends_with("not in the catalog: unobtainium"));
        let markers = scene
            .handle(Input::Status(OrderStatus {
                order_id: "o-4".into(),
                state: OrderStatus::REJECTED,
                reason: "empty".into(),
                ..OrderStatus::default()
            }))
            .unwrap();
        assert!(objects(&markers).is_empty());
        assert_eq!(scene.text(), "order o-4: REJECTED (empty)");
        assert!(scene.object_frames().is_empty());
    }

    #[test]
    fn objects_with_a_mesh_are_drawn_as_its_hull() {
        let dir = std::env::temp_dir().join(format!("viz_meshes_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let cube = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n";
        std::fs::write(dir.join("013 Apple.obj"), cube).unwrap();
        let (mut scene, count) = Scene::new(Catalog::builtin()).with_meshes(&dir);
        assert_eq!(count, 1);
        let markers = scene.handle(sequence("o-6", &["apple", "lemon"])).unwrap();
        let drawn = objects(&markers);
        assert_eq!(drawn[0].r#type, Marker::TRIANGLE_LIST);
        assert_eq!(drawn[0].points.len(), 36);
        assert_eq!(drawn[0].header.frame_id, "013_apple_1");
        assert_eq!(
            drawn[1].r#type,
            Marker::SPHERE,
            "the lemon has no mesh here"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn every_catalog_entry_gets_its_own_colour() {
        let catalog = Catalog::builtin();
        let n = catalog.objects.len();
        let colours: Vec<ColorRGBA> = (0..n).map(|i| colour_of(i, n)).collect();
        for (i, a) in colours.iter().enumerate() {
            assert!(colours[i + 1..].iter().all(|b| a != b), "colour {i} twice");
            assert!([a.r, a.g, a.b].iter().all(|c| (0.0..=1.0).contains(c)));
        }
    }
}
