# A small sweep (a few minutes of CPU at most, seconds in practice) for trying the
# command and for the tests: three walking speeds around the seed, two apex heights,
# all three models, and a short Fig. 5-style height line. Everything not set here is
# as in configs/paper_sweep.yaml (the defaults of docs/config.md).
# The top-level model is only the base config; sweep.models sets model and mu per line.
model: slip
solver:
  max_iter: 50
sweep:
  models:
    - {model: slip, branch: low_stiffness}
    - {model: slip_cop, mu: 0, branch: low_stiffness}
    - {model: slip_cop, mu: 1, branch: paper, stiffness_guess: 11.48}
  walking_speed_min_mps: 0.95
  walking_speed_max_mps: 1.15
  walking_speed_points: 3
  seed_walking_speed_mps: 1.05
  heights: [0.3, 0.7]
  height_lines:
    - {apex_speed: 0.335, touchdown_angle_deg: 76.33}
  height_line_heights: [0.4, 0.5, 0.6]
  seed_height_fraction: 0.5
  step_halvings: 2
  method: collocation
