# A sweep of stride gaits (issue 13, "unequal legs"): a hemiparetic walker whose left leg
# has 80 % of the right leg's stiffness, along one speed line over the very slow part of the
# walking range, for the three models. Every row of sweep.csv is a verified stride (right
# step, then left step) with the per-leg columns (step length, stance and swing time,
# double support, peak GRFs, COP travel), their symmetry indices and ratios
# (docs/sweep.md, "Unequal legs"; docs/outputs.md):
#   slipcop-ocp sweep configs/stride_sweep.yaml --out runs/stride_sweep
#   slipcop-ocp report runs/stride_sweep --out runs/stride_sweep/report
# The whole run takes well under a minute on two cores (docs/sweep.md, "Cost").
#
# The top-level model is only the base config; sweep.models sets model and mu per line.
model: slip
legs:
  left:
    # k_l = 0.8 k_r: the weaker (paretic) leg; touchdown angle, COP mode and COP bounds
    # as the right leg's (null), so theta0 follows Table 2 for both legs
    stiffness_scale: 0.8
touchdown_angle_deg: table2     # theta0(apex speed) from Table 2 at every speed
cop:
  # a stride needs a fixed apex COP speed (docs/formulation.md, "The stride"): the right
  # apex COP speed at 0.1 of the Table 2 bounds at every speed, as in paper_sweep.yaml
  selection: apex_speed_fraction
  apex_speed_fraction: 0.1
  lower_bound: table2
  upper_bound: table2
stiffness:
  lower: 5
  upper: 80
physical:
  leg_length_m: 1.0
  gravity_mps2: 9.81
solver:
  tol: 1.0e-10
  max_iter: 50
sweep:
  models:
    # the branches of configs/asymmetry.yaml and configs/paper_sweep.yaml: each line's
    # seed stride is reached from the step gait of its entry by the stride homotopy
    - {model: slip, branch: low_stiffness}
    - {model: slip_cop, mu: 0, branch: low_stiffness}
    - {model: slip_cop, mu: 1, branch: paper, stiffness_guess: 11.48,
       set: {cop.apex_speed_fraction: 0.05}}
  # very slow walking (0.7-1.1 m/s), every 0.1 m/s (SLIP's stride branch leaves the walking
  # strides above: an early touchdown in left single stance, caught by the judge)
  walking_speed_min_mps: 0.7
  walking_speed_max_mps: 1.1
  walking_speed_points: 5
  seed_walking_speed_mps: 1.0
  heights: [0.5]                 # the apex height at 1/2 of (sin(theta0), 1)
  height_lines: []               # no Fig. 5 height line
  families: false                # families are traced for step gaits only
  method: collocation            # stride lines are traced by collocation
