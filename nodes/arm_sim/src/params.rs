//! arm_sim's parameters, each declared once: the node's defaults, its validator and the
//! README's table come from [`declared`].

use arm_episode::episode::OBSERVE_HZ;
use cell_runtime::params::{Declared, Kind};
use cell_runtime::ParamValue;
use cell_world::cell::RATE_HZ;
use packing_msgs::topics;
use placement::MAX_ABOVE_RIM;

/// Where the execution log goes by default (`~` is the home folder).
pub const STATE_DIR: &str = "~/.ros/packing_cell/arm_sim";

/// Every parameter of arm_sim, in the README's order.
pub fn declared() -> Vec<Declared> {
    let text = |s: &str| ParamValue::String(s.into());
    vec![
        Declared::new("rate_hz", ParamValue::Double(RATE_HZ), Kind::Number(30.0..=2000.0), "physics rate"),
        Declared::new("joint_state_hz", ParamValue::Double(OBSERVE_HZ), Kind::Number(1.0..=1000.0), "rate of `/joint_states`, `/tf`, `/clock` (simulated time)"),
        Declared::new("pacing", text("fast"), Kind::OneOf(&["fast", "realtime"]), "`fast`: as fast as possible (tests, demo); `realtime`: simulated time follows the wall clock"),
        Declared::new("send_layout", ParamValue::Boolean(false), Kind::Boolean, "tell the planner, in every `/next_object` request, where the order's objects were set down on the table (it then plans on the layout). Off by default: the order people would take is not one that packs more safely (`arm_bench --layout`, its README)"),
        Declared::new("auto_execute", ParamValue::Boolean(true), Kind::Boolean, "execute each `/packing_sequence` as it arrives (off: log and ignore)"),
        Declared::new("mesh_dir", text(""), Kind::Text, "BoxED OBJ folder (e.g. `../shared/boxed/meshes`): objects become convex hulls (<= 64 points); empty: catalog primitives. A placer node must be given the same folder (`cell.sh --meshes DIR` gives both); if not, the first request fails naming both shape sets"),
        Declared::new("catalog", text(""), Kind::Text, "catalog YAML; empty: the built-in `config/catalog.yaml`"),
        Declared::new("seed", ParamValue::Integer(0), Kind::Integer(0..=i64::MAX), "table layout seed (same order + seed = bitwise-identical results)"),
        Declared::new("service_mapping", text("enhanced"), Kind::OneOf(&["enhanced", "cyclone"]), "`/next_object` mapping: `enhanced` or `cyclone`"),
        Declared::new("next_object_timeout", ParamValue::Double(10.0), Kind::Number(0.1..=3600.0), "seconds to wait for the planner"),
        Declared::new("state_dir", text(STATE_DIR), Kind::Text, "the execution log (what was started and finished)"),
        Declared::new("urdf_dir", text(""), Kind::Text, "a folder with `arm.urdf` and `cell.urdf`; empty: the copies built into the binary (`urdf/`), so an installed `arm_sim` runs anywhere"),
        Declared::new("max_above_rim", ParamValue::Double(MAX_ABOVE_RIM), Kind::Number(0.0..=0.5), "how far (m) a top may stand above the rim: placements stay under it, and \"in the box\" allows it (HERB allows 0.13)"),
        Declared::new("placer", text("in_process"), Kind::OneOf(&["in_process", "service"]), "where placements come from: `service` calls `/place_object` (the placer node), `in_process` answers the same requests with the placement library in this node (same code, same answers, no DDS)"),
        Declared::new("place_object_timeout", ParamValue::Double(60.0), Kind::Number(0.1..=3600.0), "seconds to wait for the placer (longer than its 30 s deadline)"),
        Declared::new("place_object_service", text(topics::PLACE_OBJECT.name), Kind::Name, "the placer's service; relative names resolve in the node's namespace, `/place_object` is one placer shared by cells in namespaces"),
        Declared::new("executive", ParamValue::Boolean(true), Kind::Boolean, "false: only the simulated hardware (below): the arm's two ros2_control actions, each `/packing_sequence`'s objects laid out on a fresh table for an executor to pack"),
        Declared::new("scene", text(""), Kind::Text, "BoxED scene folder (e.g. `../shared/boxed/Dataset/p10_s1`): orders are laid out as on its table, mapped into reach (`cell_world` README, Table layouts); empty: the automatic layout. A missing or malformed folder is logged as an error and the automatic layout used; an order with an item the scene's table lacks (or more copies) fails with that reason"),
    ]
}

#[cfg(test)]
cell_runtime::readme_holds_params!(declared());
