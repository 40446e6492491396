# Configuration of the pipeline's services, one section each; command-line options override these.
sim:
  seed: 2
  density: 0.1         # trees per square metre
  side_m: 50.0         # forest square
  max_velocity_m_s: 2.0
  camera: sgbm         # sgbm (rendered pairs, matched by the stereo process) | noisy | ideal
  rate_hz: 20.0        # camera (and odometry) rate
  render_threads: 2    # a pair's left and right images rendered at once (20 Hz holds on 2 cores)
  yaw_along_velocity: true   # the camera turns towards the flight (at most 0.8 rad/s), as planner: safe needs
stereo:                # matches the pairs of camera: sgbm (OpenCV StereoSGBM)
  block_size: 5
  num_disparities: 0   # 0: the VI-Sensor's 64 scaled with the pair's width
mapper:
  map: multires64x32L3@0.15
  keyframe_every: 20   # a keyframe every second at 20 Hz
  scroll_ahead: true   # a scroll goes out before the image's rays are cast: the EDT starts on it meanwhile
  vertical_deadband_m: 0.45   # the grid keeps its height while the camera stays within 0.45 m of its centre cell
  max_hit_range_m: 8.0        # depth filter (docs/GRID.md) for planner: safe: obstacles within 8 m (0: off)
  disparity_min_support: 2    # and isolated disparities dropped (0: off)
  hit_guard: false            # a hit holding the unknown cells around it (true): off with SGBM, seeds 1-20 arrived
                              # in 14 of 20 with it, 16 of 20 without (docs/results/pipeline.md)
edt:
  map: multires64x32L3@0.15
  rate_hz: 10.0        # the EDT's own rate; deltas in between are coalesced (40: every delta, docs/results/pipeline.md)
  truncation_m: 1.0
  threads: 1           # threads sharing each EDT pass (2 gained nothing here: five processes share two cores)
planner:
  planner: safe        # safe (checked stops; mirrors the occupancy, wants sim.yaw_along_velocity and the
                       # mapper's depth filter; services/README.md) | guided (search-initialised) | ewok (the thesis)
  map: multires64x32L3@0.15
  max_velocity_m_s: 5.0  # a cap: the goal's limit (sim.max_velocity_m_s) is flown when lower
  rate_hz: 10.0        # ticks at least this often ...
  tick_on_field: true  # ... and on every new distance field (a refused commit is retried on the next)
