//! Asking the planner what to pack next: the [`NextObject`] trait the executor calls before each
//! pick. [`Service`] asks it as `/next_object` is asked, with a request and a response: the node
//! sends them over DDS (`cell_runtime::call`, sent again until a timeout: the planner answers
//! from the order and what is placed alone), the bench hands them to the planner node's own
//! library; tests use plain callbacks and [`crate::policy`].

use packing_msgs::srv::{NextObjectRequest, NextObjectResponse};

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
    /// `placed`: catalog names of what is in the box, in packing order.
    fn next_object(&mut self, placed: &[String]) -> Result<NextAnswer, String>;
}

/// A callback that only names the next object (no remaining order).
impl<F: FnMut(&[String]) -> Result<Option<String>, String>> NextObject for F {
    fn next_object(&mut self, placed: &[String]) -> Result<NextAnswer, String> {
        Ok(NextAnswer {
            object: self(placed)?,
            remaining: Vec::new(),
        })
    }
}

impl NextAnswer {
    /// The answer a `/next_object` response gives: `Err` with the planner's error when it
    /// refused, no object when it says done.
    pub fn from_response(response: NextObjectResponse) -> Result<NextAnswer, String> {
        if !response.ok {
            return Err(response.error);
        }
        if response.done || response.object.is_empty() {
            return Ok(NextAnswer::default());
        }
        Ok(NextAnswer {
            object: Some(response.object),
            remaining: response.remaining,
        })
    }
}

/// Order `order_id` planned by whoever answers `call` (a `/next_object` request -> its response,
/// or why there was none).
pub struct Service<F> {
    pub order_id: String,
    pub call: F,
}

impl<F> NextObject for Service<F>
where
    F: FnMut(&NextObjectRequest) -> Result<NextObjectResponse, String>,
{
    fn next_object(&mut self, placed: &[String]) -> Result<NextAnswer, String> {
        let request = NextObjectRequest {
            order_id: self.order_id.clone(),
            placed: placed.to_vec(),
        };
        NextAnswer::from_response((self.call)(&request)?)
    }
}
