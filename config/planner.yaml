# Parameters of the sequence planner node (launch_scripts/cell.sh passes this file).
planner:
  ros__parameters:
    model: ""                 # path of a model file from `packing train`; "" = the built-in config/model.json
    method: beam3             # beam3 | beamN | greedy | choice | frequency
    beam_width: 5
    chunk_length: 3           # Beam-3's chunk
    # state_dir: ~/.ros/packing_cell/planner by default; orders and plans survive restarts there
    service_mapping: enhanced # enhanced (Fast DDS style) | cyclone (rmw_cyclonedds style)
