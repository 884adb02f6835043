# The asymmetry study (issue 13): continuation in legs.left.stiffness_scale (k_l / k_r)
# from 1 (equal legs) down to 0.6 at the Table 1 conditions, one stride branch per model.
#   python -m slipcop_ocp.stride_branches configs/asymmetry.yaml --out runs/asymmetry
# writes asymmetry.png, asymmetry.md and one branch.csv per model. One model alone:
#   slipcop-ocp continue configs/table1_slip.yaml --parameter legs.left.stiffness_scale \
#       --range 0.6 1 --direction down
# In a sweep config, sweep.asymmetry_range: [0.6, 1.0] runs the same study (and the
# report includes it).
# Non-dimensional (lengths / L0, time / sqrt(L0/g)); the base below is Table 1's SLIP.
model: slip
apex:
  speed: 0.335
  height: 0.986
touchdown_angle_deg: 76.33
stiffness:
  lower: 5
  upper: 80
  guess: 28.67
sweep:
  models:
    - {model: slip, branch: table1, stiffness_guess: 28.67}
    - {model: slip_cop, mu: 0, branch: table1, stiffness_guess: 13.39,
       set: {cop.selection: fixed_apex_speed, cop.apex_speed: 0.105}}
    - {model: slip_cop, mu: 1, branch: table1, stiffness_guess: 11.48,
       set: {cop.selection: fixed_apex_speed, cop.apex_speed: 0.087}}
output:
  dir: runs/asymmetry
