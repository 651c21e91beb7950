//! The placer's parameters, each declared once: the node's defaults, its validator and the
//! README's table come from [`declared`].

use cell_runtime::params::{Declared, Kind};
use cell_runtime::ParamValue;
use placement::{PlaceParams, MAX_ABOVE_RIM};

/// Time a request has when it says none (s).
pub const DEADLINE_S: f64 = 30.0;

/// Every parameter of the placer, in the README's order.
pub fn declared() -> Vec<Declared> {
    let text = |s: &str| ParamValue::String(s.into());
    let drop_tests = PlaceParams::default().verify_budget as i64;
    vec![
        Declared::new("mesh_dir", text(""), Kind::Text, "BoxED OBJ folder: the objects as the meshes' convex hulls (give `arm_sim` the same; `cell.sh --meshes DIR` gives both); empty: catalog primitives"),
        Declared::new("catalog", text(""), Kind::Text, "catalog YAML; empty: the built-in one"),
        Declared::new("urdf_dir", text(""), Kind::Text, "a folder with `arm.urdf` and `cell.urdf`; empty: the built-in ones"),
        Declared::new("max_above_rim", ParamValue::Double(MAX_ABOVE_RIM), Kind::Number(0.0..=0.5), "how far (m) a top may stand above the rim, unless a request says"),
        Declared::new("drop_tests", ParamValue::Integer(drop_tests), Kind::Integer(0..=1000), "most drop tests a placement, unless a request says"),
        Declared::new("workers", ParamValue::Integer(0), Kind::Integer(0..=64), "threads for full requests (quick ones have one more); 0: one per core"),
        Declared::new("deadline", ParamValue::Double(DEADLINE_S), Kind::Number(0.01..=3600.0), "s a request has when it gives none (0.01-3600); the lookahead has half of it, so on the BoxED scenes (slowest answer 1.9 s) it is never reached and the cell packs as the bench"),
        Declared::new("service_mapping", text("enhanced"), Kind::OneOf(&["enhanced", "cyclone"]), "or `cyclone`"),
    ]
}

#[cfg(test)]
cell_runtime::readme_holds_params!(declared());
