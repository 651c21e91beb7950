# /robot_description and /cell_markers (nodes/viz/README.md). Empty: the URDF and the catalog
# built into the binary (urdf/arm.urdf + urdf/cell.urdf, config/catalog.yaml).
cell_description:
  ros__parameters:
    urdf: ""
    catalog: ""
    mesh_dir: ""        # a BoxED mesh folder (../shared/boxed/meshes): objects drawn as the hulls arm_sim collides with
