//! What the arm bench needs besides the cell's own libraries: the planner node's own library
//! with one order planned ([`CellPlanner`]), and people's own placements of a BoxED scene
//! replayed in our box, counted as an episode ([`replay`]); orders packed through the launched
//! cell ([`through_cell`]); a policy's totals over a run ([`stats`]); the orders it packs
//! ([`orders`]), the speed benchmarks ([`speed`]) and the one stderr logger of the bench and its
//! examples ([`stderr_log`]).

pub mod executive;
pub mod orders;
pub mod replay;
pub mod speed;
pub mod stats;
pub mod stderr_log;
pub mod through_cell;

use packing_msgs::msg::Order;
use packing_msgs::srv::{NextObjectRequest, NextObjectResponse};

/// The planner node's own library with one order planned, as the node plans it (the published
/// sequence, careful unless told otherwise), so `/next_object` answers here as in the cell: the
/// sequence while execution follows it, re-planned after a deviation.
pub struct CellPlanner {
    planner: planning::Planner,
    /// The published sequence: the order's items in planned order, as arm_sim lays them out.
    sequence: Vec<String>,
    /// The planner's state folder, removed with it.
    _state: tempfile::TempDir,
}

impl CellPlanner {
    /// Order `order_id` of `items` planned by `method` (`choice_medoid`, the node's default;
    /// `beam3`, the paper's) with the node's default beam width and chunk length.
    pub fn new(
        model: &sequence::Model,
        method: &str,
        careful: bool,
        order_id: &str,
        items: &[String],
    ) -> anyhow::Result<CellPlanner> {
        let state = tempfile::tempdir()?;
        let (store, _) = planning::store::OrderStore::open(state.path())?;
        let method = method.parse()?;
        let mut planner = planning::Planner::new(model.clone(), method, store);
        planner.configure(method, 5, 3, careful);
        let order = Order {
            order_id: order_id.to_string(),
            items: items.to_vec(),
            ..Default::default()
        };
        let sequence = match planner.plan_order(&order)? {
            planning::Planned::New(s) => s.objects,
            planning::Planned::Known => items.to_vec(),
        };
        Ok(CellPlanner {
            planner,
            sequence,
            _state: state,
        })
    }

    /// The order's items as the planner published them (`/packing_sequence`): arm_sim lays
    /// these out on the table, in this order.
    pub fn sequence(&self) -> &[String] {
        &self.sequence
    }

    /// The planner's answer, as `/next_object` gives it.
    pub fn next_object(&self, request: &NextObjectRequest) -> NextObjectResponse {
        self.planner.next_object(request)
    }

    /// Asks this planner before every pick of its order, as the node's executor asks.
    pub fn asked(
        &self,
        order_id: &str,
    ) -> order_execution::planner_call::Service<
        impl FnMut(&NextObjectRequest) -> Result<NextObjectResponse, String> + '_,
    > {
        order_execution::planner_call::Service {
            order_id: order_id.to_string(),
            call: move |r: &NextObjectRequest| Ok(self.next_object(r)),
        }
    }
}
