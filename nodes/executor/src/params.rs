//! The executor's parameters, each declared once: the node's defaults, its validator and the
//! README's table come from [`declared`].

use cell_runtime::params::{Declared, Kind};
use cell_runtime::ParamValue;
use packing_msgs::topics;

/// Every parameter of the executor, in the README's order.
pub fn declared() -> Vec<Declared> {
    let text = |s: &str| ParamValue::String(s.into());
    vec![
        Declared::new("urdf_dir", text(""), Kind::Text, "a folder with the arm's `arm.urdf` (joints, limits, the `tcp` link) and the cell's `cell.urdf` (the `arm_mount` and `box` links); empty: the cell's own, built in"),
        Declared::new("catalog", text(""), Kind::Text, "catalog YAML (object sizes); empty: the built-in one"),
        Declared::new("max_above_rim", ParamValue::Double(0.1), Kind::Number(0.0..=0.5), "how far (m) a top may stand above the rim, for the placer and for \"in the box\""),
        Declared::new("trajectory_hz", ParamValue::Double(50.0), Kind::Number(5.0..=500.0), "points a second of the trajectories sent to the arm's controller"),
        Declared::new("controller_timeout", ParamValue::Double(60.0), Kind::Number(1.0..=3600.0), "seconds a controller goal may take before the order fails"),
        Declared::new("next_object_timeout", ParamValue::Double(10.0), Kind::Number(0.1..=3600.0), "seconds to wait for the planner"),
        Declared::new("place_object_timeout", ParamValue::Double(60.0), Kind::Number(0.1..=3600.0), "seconds to wait for the placer"),
        Declared::new("place_object_service", text(topics::PLACE_OBJECT.name), Kind::Name, "the placer's service; relative names resolve in the node's namespace"),
        Declared::new("service_mapping", text("enhanced"), Kind::OneOf(&["enhanced", "cyclone"]), "`/next_object` and `/place_object` mapping: `enhanced` or `cyclone`"),
    ]
}

#[cfg(test)]
cell_runtime::readme_holds_params!(declared());
