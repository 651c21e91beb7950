//! The sequence planner's logic, free of DDS: plans each accepted order with the learned model
//! and answers "what next?" from what has actually been placed.
//!
//! `next_object` is a function of the stored order and the request alone: while execution
//! follows the published sequence the answers follow it too; once it deviates, the rest is
//! re-planned from the last placed object and what remains. Same request, same answer, also
//! after a restart.

pub mod store;

use packing_msgs::builtin_interfaces::Time;
use packing_msgs::geometry_msgs::{Pose, PoseArray};
use packing_msgs::msg::{Order, PackingSequence};
use packing_msgs::srv::{NextObjectRequest, NextObjectResponse};
use sequence::{Method, Model, UnknownMethod};
use store::{OrderStore, StoredOrder};

pub struct Planner {
    model: Model,
    method: Method,
    catalog: catalog::Catalog,
    store: OrderStore,
    /// Plan new orders carefully ([`sequence::careful`]).
    careful: bool,
    /// Where the box's centre is in the world frame (x, y), for layouts given in `world`.
    box_xy: [f64; 2],
}

/// The box's centre in the world frame of `urdf/cell.urdf` (the `box` link), x and y. The URDF
/// is the source of truth (`cell_world` reads it; `box_picture::BOX_ORIGIN` is this too): a test
/// checks this against its `world_to_box` joint.
pub const CELL_BOX_XY: [f64; 2] = [0.48, 0.0];

/// What became of an accepted order.
#[derive(Debug)]
pub enum Planned {
    New(PackingSequence),
    /// Already planned before (a redelivery after a restart): nothing new to publish.
    Known,
}

impl Planner {
    /// A planner with the built-in catalog: products the model never saw in training are
    /// planned from their attributes ([`Model::with_catalog`]).
    pub fn new(model: Model, method: Method, store: OrderStore) -> Planner {
        let catalog = catalog::Catalog::builtin();
        Planner {
            model: model.with_catalog(&catalog),
            method,
            catalog,
            store,
            careful: true,
            box_xy: CELL_BOX_XY,
        }
    }

    /// The same planner for a cell whose box's centre is at `xy` in the world frame.
    pub fn with_box_at(mut self, xy: [f64; 2]) -> Planner {
        self.box_xy = xy;
        self
    }

    /// A layout as the model reads it: each of `names` with its pose's x, y from the box's
    /// centre (empty when the layout has no poses; intake has checked the rest).
    fn table_of(&self, names: &[String], layout: &PoseArray) -> Vec<(String, [f64; 2])> {
        let origin = match layout.header.frame_id.as_str() {
            "world" => self.box_xy,
            _ => [0.0, 0.0],
        };
        let at = |p: &Pose| [p.position.x - origin[0], p.position.y - origin[1]];
        names
            .iter()
            .zip(&layout.poses)
            .map(|(n, p)| (n.clone(), at(p)))
            .collect()
    }

    /// The same planner with another catalog (the one the intake and the arm load): its
    /// products the model never saw are planned from their size, mass, shape and load limit.
    pub fn with_catalog(mut self, catalog: catalog::Catalog) -> Planner {
        self.model = self.model.with_catalog(&catalog);
        self.catalog = catalog;
        self
    }

    /// Changes how new orders are planned (orders already planned keep their method and
    /// carefulness).
    pub fn configure(
        &mut self,
        method: Method,
        beam_width: usize,
        chunk_length: usize,
        careful: bool,
    ) {
        self.method = method;
        self.careful = careful;
        self.model.params.beam_width = beam_width.max(1);
        self.model.params.chunk = chunk_length.max(1);
    }

    pub fn method(&self) -> Method {
        self.method
    }

    pub fn order_count(&self) -> usize {
        self.store.len()
    }

    pub fn plan_order(&mut self, order: &Order) -> anyhow::Result<Planned> {
        if self.store.get(&order.order_id).is_some() {
            return Ok(Planned::Known);
        }
        let table = self.table_of(&order.items, &order.layout);
        let plan = self.model.plan_on(self.method, &[], &order.items, &table);
        let plan = self.careful_if(self.careful, plan);
        let stored = StoredOrder {
            order_id: order.order_id.clone(),
            items: order.items.clone(),
            method: self.method.to_string(),
            careful: self.careful,
            objects: plan.objects,
            scores: plan.scores,
            table,
        };
        self.store.insert(stored.clone())?;
        Ok(Planned::New(PackingSequence {
            stamp: Time::now(),
            order_id: stored.order_id,
            method: stored.method,
            objects: stored.objects,
            scores: stored.scores,
        }))
    }

    fn careful_if(&self, careful: bool, plan: sequence::Plan) -> sequence::Plan {
        if careful {
            sequence::careful::careful(plan, &self.catalog)
        } else {
            plan
        }
    }

    pub fn next_object(&self, request: &NextObjectRequest) -> NextObjectResponse {
        match self.answer(request) {
            Ok(response) => response,
            Err(error) => NextObjectResponse {
                ok: false,
                error,
                ..Default::default()
            },
        }
    }

    fn answer(&self, request: &NextObjectRequest) -> Result<NextObjectResponse, String> {
        let order = self.store.get(&request.order_id).ok_or_else(|| {
            format!(
                "unknown order {:?}: it was never accepted and planned here",
                request.order_id
            )
        })?;
        let mut placed = Vec::with_capacity(request.placed.len());
        for typed in &request.placed {
            let name = self
                .catalog
                .lookup(typed)
                .map_or(typed.as_str(), |o| o.name.as_str());
            placed.push(name.to_string());
        }
        let mut remaining = order.items.clone();
        for name in &placed {
            match remaining.iter().position(|r| r == name) {
                Some(i) => {
                    remaining.remove(i);
                }
                None if order.items.contains(name) => {
                    let ordered = order.items.iter().filter(|i| *i == name).count();
                    return Err(format!(
                        "placed lists {name:?} more often than the {ordered} ordered"
                    ));
                }
                None => {
                    return Err(format!(
                        "placed item {name:?} is not in order {:?}",
                        order.order_id
                    ))
                }
            }
        }
        if remaining.is_empty() {
            return Ok(NextObjectResponse {
                ok: true,
                done: true,
                ..Default::default()
            });
        }
        // A layout in the request is news: the rest is planned on it (the published sequence was
        // planned on the order's own, if it had one).
        if let Some(problem) = packing_msgs::layout_problem(&request.layout, order.objects.len()) {
            return Err(problem);
        }
        let told = self.table_of(&order.objects, &request.layout);
        let rest = if told.is_empty() && order.objects.starts_with(&placed) {
            order.objects[placed.len()..].to_vec()
        } else {
            let method: Method = order
                .method
                .parse()
                .map_err(|e: UnknownMethod| e.to_string())?;
            let table = if told.is_empty() { &order.table } else { &told };
            let plan = self.model.plan_on(method, &placed, &remaining, table);
            self.careful_if(order.careful, plan).objects
        };
        Ok(NextObjectResponse {
            ok: true,
            error: String::new(),
            object: rest[0].clone(),
            done: false,
            remaining: rest[1..].to_vec(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cell_box_xy_is_the_box_origin_in_the_cell_urdf() {
        // box_picture's BOX_ORIGIN is checked against urdf/cell.urdf by its own test.
        assert_eq!(box_picture::BOX_ORIGIN[..2], CELL_BOX_XY);
    }

    fn planner(dir: &std::path::Path) -> Planner {
        planner_with(dir, "beam3")
    }

    fn planner_with(dir: &std::path::Path, method: &str) -> Planner {
        let (store, _) = OrderStore::open(dir).unwrap();
        Planner::new(Model::builtin(), method.parse().unwrap(), store)
    }

    fn order(id: &str, items: &[&str]) -> Order {
        Order {
            order_id: id.into(),
            items: items.iter().map(|s| s.to_string()).collect(),
            ..Default::default()
        }
    }

    fn ask(planner: &Planner, id: &str, placed: &[String]) -> NextObjectResponse {
        planner.next_object(&NextObjectRequest {
            layout: Default::default(),
            order_id: id.into(),
            placed: placed.to_vec(),
        })
    }

    const ITEMS: [&str; 6] = [
        "101 bread",
        "003 cracker box",
        "013 apple",
        "013 apple",
        "004 sugar box",
        "007 tuna fish can",
    ];

    #[test]
    fn a_product_only_the_catalog_knows_is_planned_from_what_it_is() {
        let dir = tempfile::tempdir().unwrap();
        let products = catalog::Catalog::from_yaml(
            &format!(
                "{}  - {{ name: 200 flour bag, size: [0.16, 0.10, 0.24], mass: 2.0, shape: box }}\n",
                catalog::BUILTIN_YAML
            ),
            "test",
        )
        .unwrap();
        let mut p = planner_with(dir.path(), "choice_medoid").with_catalog(products);
        let items = ["101 bread", "013 apple", "200 flour bag", "018 plum"];
        let Planned::New(seq) = p.plan_order(&order("o-flour", &items)).unwrap() else {
            panic!("not planned")
        };
        let at = |o: &str| seq.objects.iter().position(|x| x == o).unwrap();
        assert!(at("200 flour bag") < at("101 bread"), "{:?}", seq.objects);
        assert!(seq.scores[at("200 flour bag")] > 0.0);
    }

    #[test]
    fn egg_cartons_are_planned_after_the_cans_that_would_crush_them_unless_told_otherwise() {
        // The learned plan puts the three cartons first (people did so in BoxED's p19_s1 set).
        let items = [
            "100 half egg carton",
            "100 half egg carton",
            "100 half egg carton",
            "002 masterchef can",
            "002 masterchef can",
            "005 tomato soup can",
            "007 tuna fish can",
            "103 toothpaste",
        ];
        let carton = |objects: &[String]| {
            objects
                .iter()
                .position(|o| o == "100 half egg carton")
                .unwrap()
        };
        let last_can = |objects: &[String]| {
            objects
                .iter()
                .rposition(|o| o == "002 masterchef can" || o == "005 tomato soup can")
                .unwrap()
        };
        for careful in [true, false] {
            let dir = tempfile::tempdir().unwrap();
            let mut p = planner_with(dir.path(), "choice_medoid");
            p.configure(Method::ChoiceMedoid, 5, 3, careful);
            let Planned::New(seq) = p.plan_order(&order("o-eggs", &items)).unwrap() else {
                panic!("not planned")
            };
            assert_eq!(
                carton(&seq.objects) > last_can(&seq.objects),
                careful,
                "{seq:?}"
            );
            if careful {
                // A deviation is re-planned carefully too.
                let placed = vec!["103 toothpaste".to_string()];
                let answer = ask(&p, "o-eggs", &placed);
                let mut rest = vec![answer.object.clone()];
                rest.extend(answer.remaining);
                assert!(carton(&rest) > last_can(&rest), "{rest:?}");
            }
        }
    }

    #[test]
    fn following_the_plan_returns_the_plan_then_done() {
        let dir = tempfile::tempdir().unwrap();
        let mut planner = planner(dir.path());
        let Planned::New(sequence) = planner.plan_order(&order("o1", &ITEMS)).unwrap() else {
            panic!()
        };
        assert_eq!(sequence.objects.len(), ITEMS.len());
        assert_eq!(sequence.scores.len(), ITEMS.len());
        let mut placed = Vec::new();
        for expected in &sequence.objects {
            let answer = ask(&planner, "o1", &placed);
            assert!(answer.ok, "{answer:?}");
            assert_eq!(&answer.object, expected);
            assert_eq!(answer.remaining, sequence.objects[placed.len() + 1..]);
            placed.push(answer.object);
        }
        let done = ask(&planner, "o1", &placed);
        assert!(done.ok && done.done && done.object.is_empty(), "{done:?}");
    }

    #[test]
    fn every_method_replans_deviations_the_same_way_twice() {
        for method in Method::ALL {
            let dir = tempfile::tempdir().unwrap();
            let mut planner = planner_with(dir.path(), method.name());
            let Planned::New(sequence) = planner.plan_order(&order("o1", &ITEMS)).unwrap() else {
                panic!()
            };
            let deviated = vec![sequence.objects[1].clone()];
            let answer = ask(&planner, "o1", &deviated);
            assert!(answer.ok, "{method}: {answer:?}");
            assert_eq!(answer.remaining.len(), ITEMS.len() - 2, "{method}");
            assert_eq!(
                ask(&planner, "o1", &deviated),
                answer,
                "{method}: same request, same answer"
            );
        }
    }

    #[test]
    fn a_deviation_replans_what_remains() {
        let dir = tempfile::tempdir().unwrap();
        let mut planner = planner(dir.path());
        let Planned::New(sequence) = planner.plan_order(&order("o1", &ITEMS)).unwrap() else {
            panic!()
        };
        // Someone packed the last planned object first.
        let deviated = vec![sequence.objects.last().unwrap().clone()];
        let answer = ask(&planner, "o1", &deviated);
        assert!(answer.ok, "{answer:?}");
        let mut rest = vec![answer.object.clone()];
        rest.extend(answer.remaining.clone());
        let mut expected: Vec<String> = sequence.objects[..sequence.objects.len() - 1].to_vec();
        expected.sort();
        rest.sort();
        assert_eq!(rest, expected);
        assert_eq!(
            ask(&planner, "o1", &deviated),
            answer,
            "same request, same answer"
        );
    }

    /// Poses in a row along the table, away from the box, in `frame`.
    fn in_a_row(frame: &str, n: usize, from: [f64; 2]) -> PoseArray {
        let at = |i: usize| [from[0] - 0.15 * i as f64, from[1], 0.0];
        packing_msgs::layout_of(frame, (0..n).map(at))
    }

    #[test]
    fn an_order_with_a_layout_is_planned_on_it_and_one_without_as_without_layouts() {
        let dir = tempfile::tempdir().unwrap();
        let mut planner = planner_with(dir.path(), "choice_medoid");
        let Planned::New(plain) = planner.plan_order(&order("plain", &ITEMS)).unwrap() else {
            panic!()
        };
        let model = Model::builtin().with_catalog(&catalog::Catalog::builtin());
        let items: Vec<String> = ITEMS.iter().map(|s| s.to_string()).collect();
        let without = model.plan_with(Method::ChoiceMedoid, &[], &items);
        let without = sequence::careful::careful(without, &catalog::Catalog::builtin());
        assert_eq!(
            plain.objects, without.objects,
            "no layout: the plan of a model without one"
        );
        // The same items, laid out in the world frame and in the box's: the same plan.
        let mut world = order("world", &ITEMS);
        world.layout = in_a_row("world", ITEMS.len(), [CELL_BOX_XY[0] - 0.3, 0.0]);
        let mut boxed = order("box", &ITEMS);
        boxed.layout = in_a_row("box", ITEMS.len(), [-0.3, 0.0]);
        let Planned::New(laid_out) = planner.plan_order(&world).unwrap() else {
            panic!()
        };
        let Planned::New(in_box_frame) = planner.plan_order(&boxed).unwrap() else {
            panic!()
        };
        assert_eq!(laid_out.objects, in_box_frame.objects);
        let mut sorted = laid_out.objects.clone();
        sorted.sort();
        let mut expected = items.clone();
        expected.sort();
        assert_eq!(sorted, expected, "every item planned once");
        // A layout in the request plans on it; a bad one is refused with the reason.
        let mut request = NextObjectRequest {
            order_id: "plain".into(),
            layout: in_a_row("world", ITEMS.len(), [CELL_BOX_XY[0] - 0.3, 0.0]),
            ..Default::default()
        };
        let answer = planner.next_object(&request);
        assert!(answer.ok, "{answer:?}");
        request.layout.poses.pop();
        let refused = planner.next_object(&request);
        assert!(
            !refused.ok && refused.error.contains("5 poses for 6 items"),
            "{refused:?}"
        );
    }

    #[test]
    fn bad_requests_say_why() {
        let dir = tempfile::tempdir().unwrap();
        let mut planner = planner(dir.path());
        planner.plan_order(&order("o1", &ITEMS)).unwrap();
        let unknown = ask(&planner, "nope", &[]);
        assert!(
            !unknown.ok && unknown.error.contains("unknown order"),
            "{unknown:?}"
        );
        let foreign = ask(&planner, "o1", &["058 golf ball".into()]);
        assert!(
            !foreign.ok && foreign.error.contains("not in order"),
            "{foreign:?}"
        );
        let apples = vec!["apple".to_string(); 3];
        let too_many = ask(&planner, "o1", &apples);
        assert!(
            !too_many.ok && too_many.error.contains("more often than the 2 ordered"),
            "{too_many:?}"
        );
    }

    #[test]
    fn orders_survive_a_restart() {
        let dir = tempfile::tempdir().unwrap();
        let mut first = planner(dir.path());
        let Planned::New(sequence) = first.plan_order(&order("o1", &ITEMS)).unwrap() else {
            panic!()
        };
        let placed = sequence.objects[..2].to_vec();
        let before = ask(&first, "o1", &placed);
        drop(first);
        let mut second = planner(dir.path());
        assert_eq!(ask(&second, "o1", &placed), before);
        assert!(matches!(
            second.plan_order(&order("o1", &ITEMS)).unwrap(),
            Planned::Known
        ));
    }
}
