# Object catalog of the packing cell: the 24 BoxED objects and the box they go into.
#
# Sizes are upright bounding boxes in metres, [x, y, z] with z up (REP 103), measured from the
# BoxED meshes and the Unity scene (see the dataset's README). Masses in kg, from the Unity scene.
# `shape` is the collision primitive that fits the real object; its dimensions follow from `size`:
#   box: the size itself; cylinder: axis z, radius = max(x, y) / 2, height = z;
#   sphere: radius = max(x, y, z) / 2; capsule: axis along the longest side, radius = middle side / 2.
# `load_limit` (N) marks fragile items: the most weight that may rest on them; absent = robust.
# `upright_only: true` keeps an item as it stands on the table (never turned onto another face).
# `fragile: true` may be written too (it then requires a `load_limit`); `estimated: true` marks
# sizes that were estimated, not measured.
#
# To add a product, add one line with name, size, mass, shape (and load_limit if fragile), e.g.
#   - { name: 200 flour bag, size: [0.16, 0.10, 0.24], mass: 2.0, shape: box }
# Names must be unique also without their number. The planner plans a product no demonstration
# has shown from these attributes (crates/catalog/README.md, crates/sequence/README.md).
version: 1
box:
  inner: [0.346, 0.228, 0.165]
  wall: 0.016
  floor: 0.015
table_height: 0.85
material: { friction: 0.4, restitution: 0.27 }
gripper_friction: 0.1
objects:
  - { name: 002 masterchef can,  size: [0.064, 0.064, 0.088], mass: 0.4,  shape: cylinder }
  - { name: 003 cracker box,     size: [0.072, 0.164, 0.213], mass: 0.4,  shape: box }
  - { name: 004 sugar box,       size: [0.049, 0.094, 0.176], mass: 0.2,  shape: box }
  - { name: 005 tomato soup can, size: [0.068, 0.068, 0.102], mass: 0.4,  shape: cylinder }
  - { name: 006 mustard bottle,  size: [0.097, 0.067, 0.191], mass: 1.0,  shape: box }
  - { name: 007 tuna fish can,   size: [0.086, 0.086, 0.034], mass: 0.2,  shape: cylinder }
  - { name: 008 pudding box,     size: [0.138, 0.129, 0.039], mass: 0.2,  shape: box }
  - { name: 010 potted meat can, size: [0.102, 0.060, 0.084], mass: 0.5,  shape: box }
  - { name: 011 banana,          size: [0.109, 0.178, 0.037], mass: 0.15, shape: box,      load_limit: 2.0, upright_only: true }
  - { name: 012 strawberry,      size: [0.045, 0.045, 0.046], mass: 0.05, shape: sphere,   load_limit: 1.0 }
  - { name: 013 apple,           size: [0.075, 0.075, 0.072], mass: 0.1,  shape: sphere,   load_limit: 10.0 }
  - { name: 014 lemon,           size: [0.061, 0.059, 0.053], mass: 0.15, shape: sphere }
  - { name: 015 peach,           size: [0.062, 0.063, 0.059], mass: 0.15, shape: sphere,   load_limit: 3.0 }
  - { name: 016 pear,            size: [0.067, 0.100, 0.066], mass: 0.1,  shape: capsule,  load_limit: 5.0 }
  - { name: 017 orange,          size: [0.072, 0.074, 0.071], mass: 0.15, shape: sphere }
  - { name: 018 plum,            size: [0.057, 0.055, 0.053], mass: 0.08, shape: sphere,   load_limit: 3.0 }
  - { name: 021 bleach cleanser, size: [0.102, 0.068, 0.251], mass: 0.5,  shape: box }
  - { name: 025 mug,             size: [0.117, 0.093, 0.081], mass: 0.2,  shape: cylinder }
  - { name: 057 racquetball,     size: [0.056, 0.056, 0.056], mass: 0.1,  shape: sphere }
  - { name: 058 golf ball,       size: [0.043, 0.043, 0.043], mass: 0.1,  shape: sphere }
  # Not measured in BoxED (no model): a half-dozen carton is about 15.5 x 10.5 x 7 cm; eggs crack.
  - { name: 100 half egg carton, size: [0.155, 0.105, 0.070], mass: 0.25, shape: box,      load_limit: 3.0, estimated: true, upright_only: true }
  - { name: 101 bread,           size: [0.088, 0.186, 0.066], mass: 0.1,  shape: box,      load_limit: 2.0 }
  # BoxED measured toothpaste and brush together (0.203 x 0.071 x 0.054); each alone is estimated.
  - { name: 102 toothbrush,      size: [0.190, 0.025, 0.022], mass: 0.05, shape: box,      estimated: true }
  - { name: 103 toothpaste,      size: [0.195, 0.045, 0.035], mass: 0.1,  shape: box,      estimated: true }
