//! The robot description, as `robot_state_publisher` would publish it: one URDF holding the cell
//! (`urdf/cell.urdf`: world, table, box, arm mount) and the arm (`urdf/arm.urdf`), the arm's
//! `base_link` bolted to `arm_mount` by a fixed joint. Both files are embedded at build time, so
//! an installed binary needs no source tree; a parameter may point at another URDF instead.
//!
//! RViz and Foxglove draw each link's visuals in the `/tf` frame of the link's name, and the arm
//! simulation publishes every link (and `table`, `box`) on `/tf`, so the drawing follows the arm.

/// `urdf/arm.urdf` as built into this binary.
pub const ARM_URDF: &str = include_str!("../../../urdf/arm.urdf");
/// `urdf/cell.urdf` as built into this binary.
pub const CELL_URDF: &str = include_str!("../../../urdf/cell.urdf");

/// The arm and the cell as one `<robot name="packing_cell">`.
pub fn robot_description() -> Result<String, String> {
    merge(CELL_URDF, ARM_URDF)
}

/// The URDF of `cell` with the links, joints and materials of `arm` added, and `arm_mount` ->
/// `base_link` fixed (the mount is where `arm.urdf`'s base sits).
pub fn merge(cell: &str, arm: &str) -> Result<String, String> {
    let (cell_open, cell_body) = robot_body(cell).map_err(|e| format!("cell URDF: {e}"))?;
    let (_, arm_body) = robot_body(arm).map_err(|e| format!("arm URDF: {e}"))?;
    for needed in ["name=\"arm_mount\"", "name=\"base_link\""] {
        if !cell_body.contains(needed) && !arm_body.contains(needed) {
            return Err(format!("no link {needed} to join the arm to the cell"));
        }
    }
    Ok(format!(
        "<?xml version=\"1.0\"?>\n{cell_open}\n{cell_body}\n\
         <joint name=\"arm_mount_to_base_link\" type=\"fixed\">\n    \
         <parent link=\"arm_mount\"/><child link=\"base_link\"/>\n    \
         <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n  </joint>\n{arm_body}\n</robot>\n"
    ))
}

/// The `<robot ...>` tag and what lies between it and `</robot>`.
fn robot_body(urdf: &str) -> Result<(&str, &str), String> {
    let start = urdf.find("<robot").ok_or("no <robot> element")?;
    let open_end = urdf[start..].find('>').ok_or("unterminated <robot> tag")? + start + 1;
    let close = urdf.rfind("</robot>").ok_or("no </robot>")?;
    if close < open_end {
        return Err("</robot> before <robot>".into());
    }
    Ok((
        &urdf[start..open_end],
        urdf[open_end..close].trim_matches('\n'),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_description_holds_every_link_of_the_arm_and_the_cell_once() {
        let urdf = robot_description().unwrap();
        assert!(urdf.starts_with("<?xml"));
        assert_eq!(urdf.matches("<robot").count(), 1);
        assert_eq!(urdf.matches("</robot>").count(), 1);
        for link in [
            "world",
            "table",
            "box",
            "arm_mount",
            "base_link",
            "shoulder_link",
            "wrist_3_link",
            "tool0",
            "left_finger",
            "right_finger",
            "tcp",
        ] {
            let tag = format!("<link name=\"{link}\"");
            assert_eq!(urdf.matches(&tag).count(), 1, "{link}");
        }
        assert!(urdf.contains("<parent link=\"arm_mount\"/><child link=\"base_link\"/>"));
    }

    #[test]
    fn a_file_that_is_not_a_robot_is_refused_with_a_reason() {
        assert!(merge("<html></html>", ARM_URDF)
            .unwrap_err()
            .contains("cell URDF: no <robot>"));
        assert!(merge(CELL_URDF, "<robot name=\"x\">")
            .unwrap_err()
            .contains("arm URDF: no </robot>"));
    }
}
