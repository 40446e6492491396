# The pipeline tuned for latency (tools/latency.sh): the EDT runs on every map delta and the planner
# replans on every new distance field, so the end-to-end latency from a disparity image to the
# trajectory planned on it is the chain's compute and transport time, not the waiting for a rate.
sim:
  seed: 2              # a forest the guided planner crosses (seed 1 ends in a collision after 14 s, too few
                       # trajectories for a p99); docs/results/pipeline.md has both
  density: 0.05
  side_m: 30.0
  max_velocity_m_s: 1.5
  camera: noisy
  rate_hz: 20.0
stereo:
  block_size: 5
mapper:
  map: multires64x32L3@0.15
  keyframe_every: 20
  scroll_ahead: true   # a scroll goes out before the image's rays are cast: the EDT starts on it meanwhile
  vertical_deadband_m: 0.45   # the grid keeps its height while the camera stays within 0.45 m of its centre cell
  max_hit_range_m: 0.0        # depth filter (docs/GRID.md), off: 0; for planner: safe 8.0 (obstacles within 8 m)
  disparity_min_support: 0    # and 2 (isolated disparities dropped)
  hit_guard: false            # and true (a hit holds the unknown cells around it)
edt:
  map: multires64x32L3@0.15
  rate_hz: 40.0        # at most; in practice every delta (20 Hz)
  truncation_m: 1.0
  threads: 1           # threads sharing each EDT pass (2 gained nothing here: five processes share two cores)
planner:
  planner: guided      # the planner a user would pick (ewok: the thesis baseline)
  map: multires64x32L3@0.15
  max_velocity_m_s: 5.0  # a cap: the goal's limit (sim.max_velocity_m_s) is flown when lower
  rate_hz: 2.0         # at least; and on every new field
  tick_on_field: true
