//! What a careful packer changes in a plan learned from people: a fragile object waits until
//! nothing left to pack could crush it, neither one object heavier than its load limit nor a
//! pile of lighter ones (what is left of the objects that bear more than it, together heavier
//! than its limit). Otherwise the plan's order stays as it is.
//!
//! People in BoxED packed in VR, where nothing breaks: they put the egg cartons first in 7 of
//! 187 scenes with one, and a plan learned from them does so too; the arm then has to leave
//! the cans (0.4 kg on a 3 N carton) on the table or overload the eggs. No mug, apple or orange
//! is heavier than a carton's 3 N, but the arm stacks what comes later onto what is in the
//! box, and a carton packed before them carried 4-7 N of them on shared scenes no one tuned on.

use crate::attributes::Attributes;
use crate::plan::Plan;
use catalog::Catalog;

/// `plan` with each fragile object moved after the objects that could crush it: every object
/// whose weight is above its load limit, and, of the objects that bear more than it (robust,
/// or with a higher limit), as many as it takes to leave no more than its limit in weight
/// after it. The objects keep their scores; objects the catalog does not know are neither
/// fragile nor heavy. Copies of one product never hold each other back, and where fragile
/// objects would each wait for the other, the plan's first of them goes first.
pub fn careful(plan: Plan, catalog: &Catalog) -> Plan {
    let spec = |name: &str| catalog.lookup(name);
    let weight: Vec<f64> = plan
        .objects
        .iter()
        .map(|o| spec(o).map_or(0.0, |s| Attributes::from_spec(s).weight()))
        .collect();
    let limit: Vec<Option<f64>> = plan
        .objects
        .iter()
        .map(|o| spec(o).and_then(|s| s.load_limit))
        .collect();
    // Object j bears more than object i (robust, or fragile with a higher limit).
    let bears_more =
        |j: usize, i: usize| limit[j].is_none_or(|lj| limit[i].is_some_and(|li| lj > li));
    let mut left: Vec<usize> = (0..plan.objects.len()).collect();
    let mut order = Vec::with_capacity(left.len());
    while !left.is_empty() {
        let crushed = |i: usize| {
            limit[i].is_some_and(|l| {
                let others = left.iter().filter(|&&j| plan.objects[j] != plan.objects[i]);
                let pile: f64 = others
                    .clone()
                    .filter(|&&j| bears_more(j, i))
                    .map(|&j| weight[j])
                    .sum();
                pile > l || others.clone().any(|&j| weight[j] > l)
            })
        };
        let k = left.iter().position(|&i| !crushed(i)).unwrap_or(0);
        order.push(left.remove(k));
    }
    Plan {
        objects: order.iter().map(|&i| plan.objects[i].clone()).collect(),
        scores: order
            .iter()
            .map(|&i| plan.scores.get(i).copied().unwrap_or(0.0))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(objects: &[&str]) -> Plan {
        Plan {
            objects: objects.iter().map(|s| s.to_string()).collect(),
            scores: (0..objects.len()).map(|i| i as f64).collect(),
        }
    }

    #[test]
    fn egg_cartons_wait_for_the_cans() {
        let p = careful(
            plan(&[
                "100 half egg carton",
                "100 half egg carton",
                "007 tuna fish can",
                "002 masterchef can",
                "013 apple",
                "005 tomato soup can",
            ]),
            &Catalog::builtin(),
        );
        assert_eq!(
            p.objects,
            [
                "007 tuna fish can",
                "002 masterchef can",
                "013 apple",
                "005 tomato soup can",
                "100 half egg carton",
                "100 half egg carton",
            ]
        );
        assert_eq!(p.scores, [2.0, 3.0, 4.0, 5.0, 0.0, 1.0]);
    }

    #[test]
    fn an_egg_carton_waits_until_the_light_fruit_left_weighs_no_more_than_it_bears() {
        // Three oranges (1.5 N each) outweigh the carton's 3 N, two do not; the strawberry
        // (1 N limit) bears less than the carton and does not hold it back.
        let p = careful(
            plan(&[
                "100 half egg carton",
                "017 orange",
                "017 orange",
                "017 orange",
                "012 strawberry",
            ]),
            &Catalog::builtin(),
        );
        assert_eq!(
            p.objects,
            [
                "017 orange",
                "100 half egg carton",
                "017 orange",
                "017 orange",
                "012 strawberry"
            ]
        );
    }

    #[test]
    fn a_plan_that_already_packs_carefully_is_unchanged() {
        let objects = [
            "003 cracker box",
            "006 mustard bottle",
            "101 bread",
            "012 strawberry",
            "unknown thing",
        ];
        let p = careful(plan(&objects), &Catalog::builtin());
        assert_eq!(p.objects, objects);
    }

    #[test]
    fn the_strawberry_waits_for_the_heavier_fruit_and_the_bread_for_the_egg_carton() {
        let p = careful(
            plan(&[
                "012 strawberry",
                "101 bread",
                "014 lemon",
                "100 half egg carton",
            ]),
            &Catalog::builtin(),
        );
        assert_eq!(
            p.objects,
            [
                "014 lemon",
                "100 half egg carton",
                "012 strawberry",
                "101 bread"
            ]
        );
    }
}
