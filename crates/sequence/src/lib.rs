//! Sequence learning for the packing cell: learns from human demonstrations (BoxED, or bags
//! recorded in the cell) the order in which people pack groceries, and plans that order for a
//! new set of items.
//!
//! Demonstrations come from the `boxed` crate (BoxED scenes) or from bags (`bag`).
//!
//! - [`chain`]: the paper's Markov chain (support-thresholded pairs) and its transition levels.
//! - [`attributes`]: what an object is (catalog size, mass, shape, fragility) as features, and
//!   the similarity that lets an object no demonstration showed be planned from them.
//! - [`beam`]: the modified beam search (greedy, Beam-N, Beam-3) over any step model.
//! - [`layout`]: where an order's objects lie on the table, and the layout features.
//! - [`careful`]: a plan with each fragile object after whatever would crush it.
//! - [`features`]: the choice model's features by name, one constant per weight.
//! - [`choice`]: the better model, a regularised conditional-logit choice model.
//! - [`model`]: [`Model`] (everything trained) and [`train`].
//! - [`method`]: [`Method`], the planning methods by name.
//! - [`plan`]: [`Model::plan`] and [`Model::next`], planning by method; the plans drawn from
//!   the choice model are in the private module `choice_plans`, which walks the private
//!   `walker` (the choice model's distribution in O(objects left) per step).
//! - [`format`](mod@format): the versioned JSON model file ([`Model::load`], [`Model::save`]).
//! - [`table`]: the choice model's tables, dense while small, sparse (cells seen) when large.
//!
//! How well the models do against people (evaluation, the two-sample test, pictures, the bench)
//! is the crate `sequence_research`, which depends on this one; the planner links only this.
//!
//! The planner node calls [`Model::builtin`] or [`Model::load`], then [`Model::plan_with`] (or
//! [`Model::plan`] with a method name).

pub mod attributes;
pub mod beam;
pub mod careful;
pub mod chain;
pub mod choice;
mod choice_plans;
pub mod features;
pub mod format;
pub mod layout;
pub mod method;
pub mod model;
pub mod plan;
pub mod table;
mod walker;

pub use choice::ChoiceParams;
pub use format::ModelError;
pub use method::{Method, UnknownMethod};
pub use model::{
    train, train_with_catalog, Model, ObjectStats, Sampling, TrainParams, TrainingSummary,
};
pub use plan::Plan;

#[cfg(test)]
mod shared_dataset_tests {
    //! Checks on the shared BoxED scenes; skipped (with a message) when they are absent.
    use super::*;
    use boxed::dataset;
    use std::path::PathBuf;

    pub fn shared_dataset() -> Option<PathBuf> {
        boxed::dataset::shared_for_tests()
    }

    #[test]
    fn paper_chain_on_the_shared_scenes() {
        let Some(dir) = shared_dataset() else { return };
        let demos = dataset::load_demonstrations(&dir).unwrap();
        assert_eq!(demos.len(), 228);
        let m = train(&demos, &TrainParams::default());
        assert_eq!(m.pairs.len(), 179);
        assert_eq!(m.pairs.iter().filter(|p| p.from == p.to).count(), 24);
        let start = |to: &str| {
            m.pairs
                .iter()
                .find(|p| p.from == "start" && p.to == to)
                .map(|p| p.probability)
                .unwrap_or(0.0)
        };
        assert!(
            (start("003 cracker box") - 0.456).abs() < 0.0005,
            "{}",
            start("003 cracker box")
        );
        assert!((start("004 sugar box") - 0.175).abs() < 0.0005);
        assert!((start("021 bleach cleanser") - 0.165).abs() < 0.0005);
        assert!((start("010 potted meat can") - 0.068).abs() < 0.0005);
        assert!((start("008 pudding box") - 0.058).abs() < 0.0005);
    }

    #[test]
    fn builtin_model_is_the_one_trained_on_the_shared_scenes() {
        let Some(dir) = shared_dataset() else { return };
        let demos = dataset::load_demonstrations(&dir).unwrap();
        let m = train(&demos, &Model::builtin().params);
        let b = Model::builtin();
        assert_eq!(b.pairs.len(), m.pairs.len());
        assert_eq!(b.training.sequences, 228);
        let items: Vec<String> = demos[0].objects.clone();
        let c = demos[0].objects[..3].to_vec();
        let (db, dm) = (
            b.next_with(Method::Choice, &c, &items[3..]).unwrap(),
            m.next_with(Method::Choice, &c, &items[3..]).unwrap(),
        );
        for (x, y) in db.iter().zip(&dm) {
            assert!(x.0 == y.0 && (x.1 - y.1).abs() < 1e-6, "{db:?} {dm:?}");
        }
        for &method in b.methods() {
            assert_eq!(
                b.plan_with(method, &[], &items).objects,
                m.plan_with(method, &[], &items).objects,
                "{method}"
            );
        }
    }

    #[test]
    fn trajectories_load_for_a_shared_scene() {
        let Some(dir) = shared_dataset() else { return };
        let s = dataset::load_scene(
            &dir.join("p10_s1"),
            dataset::LoadOptions { trajectories: true },
        )
        .unwrap();
        assert_eq!(s.trajectories.len(), s.order().len());
        assert!(s.trajectories.iter().all(|t| !t.samples.is_empty()));
        assert!(s.camera.as_ref().is_some_and(|c| c.len() > 10));
    }
}
