//! Asking the planner what to pack next: the [`NextObject`] trait the executor calls before each
//! pick. The node asks `/next_object` over DDS and the bench the planner node's own library, both
//! through `order_execution::planner_call`; tests use plain callbacks and [`crate::policy`].

use crate::outcome::OrderFailure;

/// The planner's answer.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NextAnswer {
    /// What to pack next (catalog name, or what people type); `None` when the order is done.
    pub object: Option<String>,
    /// The planned order of what is left after `object` (may be empty when the planner does not
    /// say): where the executor looks when `object` fits nowhere now.
    pub remaining: Vec<String>,
}

/// What the executor asks before every pick.
pub trait NextObject {
    /// `placed`: catalog names of what is in the box, in packing order; `table`: where each
    /// object of the order was set down on the table before packing (world x, y), in the
    /// order of [`crate::sequencing::Packer::objects`], or nothing. `Err` ends the order: a
    /// failed planner (`OrderFailure::Planner`), a cancel or a shutdown.
    fn next_object(
        &mut self,
        placed: &[String],
        table: &[[f64; 2]],
    ) -> Result<NextAnswer, OrderFailure>;
}

/// A callback that only names the next object (no remaining order); its `Err` is the planner's
/// failure.
impl<F: FnMut(&[String]) -> Result<Option<String>, String>> NextObject for F {
    fn next_object(
        &mut self,
        placed: &[String],
        _: &[[f64; 2]],
    ) -> Result<NextAnswer, OrderFailure> {
        Ok(NextAnswer {
            object: self(placed).map_err(OrderFailure::Planner)?,
            remaining: Vec::new(),
        })
    }
}
