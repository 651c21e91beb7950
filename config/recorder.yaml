# Parameters of the demonstration recorder (rosbag2 bags, MCAP storage).
recorder:
  ros__parameters:
    output: bags/demos         # bag directory (or, with per_scene, the folder of per-scene bags)
    autostart: true            # record from the start; else wait for the start service
    per_scene: false           # one bag per /demo/scene
    compression: zstd          # zstd | lz4 | none
    chunk_size_kb: 1024
    split_size_mb: 0           # 0 = no split by size
    split_duration_s: 0.0      # 0 = no split by duration
    flush_period_s: 0.5        # a kill -9 loses at most this much
    service_mapping: enhanced
