# Parameters of the VR stream simulator (launch_scripts/record_demos.sh sets the ones it needs).
vr_sim:
  ros__parameters:
    dataset: ""                # BoxED Dataset folder; "" = BOXED_DATASET or ../shared/boxed/Dataset
    scenes: ""                 # e.g. "p10_s1 p10_s2"; "" = every scene
    rate: "1"                  # 1 = real time, 10 = ten times faster, max = as fast as possible
    clock: true                # publish /clock (sim time)
    wait_for_recorder: false   # pace on the recorder's acknowledgements
    window: 1000               # most messages in flight when pacing on the recorder
    wait_for_subscribers: false
    scene_gap: 1.0             # seconds between scenes
    timeout: 30.0
