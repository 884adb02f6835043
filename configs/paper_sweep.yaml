# The paper's whole study (Algorithm 1, Figs. 5 and 6), as one sweep:
#   slipcop-ocp sweep configs/paper_sweep.yaml --out runs/paper_sweep
# See docs/sweep.md. All model quantities are non-dimensional (paper convention);
# walking speeds are in m/s and become apex speeds v / sqrt(g L0) with physical.*.
#
# The top-level model is only the base config; sweep.models sets model and mu per line.
model: slip
touchdown_angle_deg: table2     # theta0(apex speed) from Table 2 at every speed
cop:
  # The apex COP speed is fd_LB + 0.1 (fd_UB - fd_LB) at every speed: inside the Table 2
  # bounds wherever they are (a fixed value such as Table 1's 0.105 falls below fd_LB
  # above apex speed 0.51, i.e. 1.6 m/s), and close to Table 1 at apex speed 0.335
  # (0.108 vs 0.105), so the seeds are the paper's gaits (mu = 1 uses 0.05, below).
  # A line follows this rule; the families (sweep.families) cover every COP speed.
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
  # Every converged gait of this sweep needs <= 6 IPOPT iterations (measured: seeds 3-6,
  # warm steps 2-5), while a point without a gait costs up to max_iter iterations (~20 ms
  # each) for every try; past the ends of the branches most points are such points.
  # 15 leaves a factor 2.5 over the largest converged count.
  max_iter: 15
sweep:
  models:
    # SLIP: the default guess scans the stiffness and takes the lowest root: the
    # low-stiffness branch (Table 1: k = 28.56; the other is k = 53.12)
    - {model: slip, branch: low_stiffness}
    # SLIP_COP mu = 0: lowest-stiffness branch (Table 1: k = 13.44; other 55.81)
    - {model: slip_cop, mu: 0, branch: low_stiffness}
    # SLIP_COP mu = 1: the branch of the paper's Table 1 gait (k = 11.61 of the four);
    # Table 1's apex COP speed 0.087 is at 0.047 of the bounds' interval (mu = 0's 0.105
    # at 0.092), so this line keeps the fraction at 0.05
    - {model: slip_cop, mu: 1, branch: paper, stiffness_guess: 11.48,
       set: {cop.apex_speed_fraction: 0.05}}
  # Fig. 6: walking speeds 0.7-2.19 m/s (the paper's five speed classes), every
  # 0.1 m/s: 5 very slow, 2 slow, 2 normal, 2 fast, 5 very fast grid points
  walking_speed_min_mps: 0.7
  walking_speed_max_mps: 2.19
  walking_speed_points: 16
  seed_walking_speed_mps: 1.05  # Table 1's apex speed 0.335 at L0 = 1 m
  # apex heights at 1/4, 1/2, 3/4 of (sin(theta0), 1) at each speed; Fig. 6 averages
  # over the heights of a speed
  heights: 3
  # Fig. 5: apex heights across (sin(76.33 deg), 1) at apex speed 0.335
  height_lines:
    - {apex_speed: 0.335, touchdown_angle_deg: 76.33}
  height_line_heights: 15
  seed_height_fraction: 0.5      # next to Table 1's apex height 0.986 (fraction 0.506)
  step_halvings: 2
  method: collocation
  # At every grid point of the SLIP_COP models, trace the family of gaits in the apex COP
  # speed within the Table 2 bounds (families.csv): it replaces hand-chosen COP fractions
  # for the question "is there a gait at this speed?" (docs/sweep.md)
  families: true
