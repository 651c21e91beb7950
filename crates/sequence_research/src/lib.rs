//! Research on the packing-order models of [`sequence`]: how they do against people, and the
//! tools to find out. The planner does not link this crate.
//!
//! - [`eval`]: cross-validation by participant, metrics, the human-likeness two-sample test, the
//!   temperature frontier and the unseen-object study.
//! - [`optim`]: the L-BFGS minimiser of the two-sample test's logistic regression.
//! - [`svg`]: the chain as a picture.
//! - [`synth`]: synthetic catalogs for scale tests.
//!
//! `sequence_bench` (`src/bin`) measures training and planning speed.

pub mod eval;
pub mod optim;
pub mod svg;
pub mod synth;
