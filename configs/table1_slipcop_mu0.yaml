# Paper Table 1, SLIP_COP mu = 0 column (constant COP speed): apex speed 0.335, apex
# height 0.986, theta0 = 76.33 deg, apex COP speed 0.105. Non-dimensional.
# With the apex COP speed fixed two gaits exist (k = 13.44 and k = 55.81); the stiffness
# guess picks the one nearest the paper's k = 13.39.
model: slip_cop
mu: 0
apex:
  speed: 0.335
  height: 0.986
touchdown_angle_deg: 76.33
cop:
  selection: fixed_apex_speed
  apex_speed: 0.105
  lower_bound: table2
  upper_bound: table2
stiffness:
  lower: 5
  upper: 80
  guess: 13.39
output:
  dir: runs/table1_slipcop_mu0
