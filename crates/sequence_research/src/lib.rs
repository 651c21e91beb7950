//! Research on the packing-order models of [`sequence`]: how they do against people, and the
//! tools to find out. The planner does not link this crate.
//!
//! - [`eval`]: cross-validation by participant (or train on one set, test on another), every
//!   method, every metric.
//! - [`c2st`]: the human-likeness two-sample test.
//! - [`frontier`]: tau against c2st for the ways of drawing plans.
//! - [`unseen`]: objects no demonstration has shown, planned from their catalog entry.
//! - [`optim`]: the L-BFGS minimiser of the two-sample test's logistic regression.
//! - [`svg`]: the chain as a picture.
//! - [`synth`]: synthetic catalogs for scale tests.
//!
//! `sequence_bench` (`src/bin`) measures training and planning speed.

pub mod c2st;
pub mod eval;
pub mod frontier;
pub mod optim;
pub mod svg;
pub mod synth;
pub mod unseen;
