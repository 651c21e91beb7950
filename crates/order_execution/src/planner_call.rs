//! `/next_object` as the executor asks it: a request with what is packed, the planner's response
//! turned into the episode's [`NextAnswer`]. The node sends the request over DDS
//! (`cell_runtime::call`, sent again until a timeout: the planner answers from the order and what
//! is placed alone); the bench hands it to the planner node's own library.

use arm_episode::{NextAnswer, NextObject, OrderFailure};
use packing_msgs::srv::{NextObjectRequest, NextObjectResponse};

/// The answer a `/next_object` response gives: `Err` with the planner's error when it refused,
/// no object when it says done.
pub fn answer_of(response: NextObjectResponse) -> Result<NextAnswer, OrderFailure> {
    if !response.ok {
        return Err(OrderFailure::Planner(response.error));
    }
    if response.done || response.object.is_empty() {
        return Ok(NextAnswer::default());
    }
    Ok(NextAnswer {
        object: Some(response.object),
        remaining: response.remaining,
    })
}

/// The request before a pick: what is placed, and where the order's objects lay on the table
/// (world x, y, in the order of the packing sequence the arm laid out; none when not known).
pub fn request(order_id: &str, placed: &[String], table: &[[f64; 2]]) -> NextObjectRequest {
    let layout = match table {
        [] => Default::default(),
        _ => packing_msgs::layout_of("world", table.iter().map(|&[x, y]| [x, y, 0.0])),
    };
    NextObjectRequest {
        order_id: order_id.to_string(),
        placed: placed.to_vec(),
        layout,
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
    fn next_object(
        &mut self,
        placed: &[String],
        table: &[[f64; 2]],
    ) -> Result<NextAnswer, OrderFailure> {
        let request = request(&self.order_id, placed, table);
        answer_of((self.call)(&request).map_err(OrderFailure::Planner)?)
    }
}
