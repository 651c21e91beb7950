# Parameters of the sequence planner node (launch_scripts/cell.sh passes this file).
planner:
  ros__parameters:
    model: ""                 # path of a model file from `packing train`; "" = the built-in config/model.json
    method: choice_medoid     # the best on held-out people; or beam3 (the paper), beamN, greedy, choice, choice_mean, choice_sample, choice_consensus (best Kendall tau), frequency
    careful: true             # each fragile item after whatever would crush it (people in VR broke nothing); false = the plan as learned
    beam_width: 5
    chunk_length: 3           # Beam-3's chunk
    # state_dir: ~/.ros/packing_cell/planner by default; orders and plans survive restarts there
    service_mapping: enhanced # enhanced (Fast DDS style) | cyclone (rmw_cyclonedds style)
    catalog: ""               # catalog YAML, the same the intake and arm_sim load; "" = built-in
    box_x: 0.48               # the box's centre in the world frame (urdf/cell.urdf), for order
    box_y: 0.0                #   layouts given in frame `world`
    order_memory_s: 604800.0  # orders and plans are kept this long in state_dir (0 = for ever)
    busy_poll_us: 1000        # stay awake this long after each request (0 = always sleep): halves /next_object latency
