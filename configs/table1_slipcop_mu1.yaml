# Paper Table 1, SLIP_COP mu = 1 column (COP accelerated by the fore-aft GRF): apex
# speed 0.335, apex height 0.986, theta0 = 76.33 deg, apex COP speed 0.087.
# Non-dimensional. Four gaits exist with this apex COP speed, (k, fd_touchdown) =
# (10.115, 0.423), (11.612, 0.188), (60.887, 0.177), (64.960, 0.179); the stiffness guess
# (the paper's k = 11.48) with the symmetric touchdown COP speed guess picks (11.612, 0.188).
model: slip_cop
mu: 1
apex:
  speed: 0.335
  height: 0.986
touchdown_angle_deg: 76.33
cop:
  selection: fixed_apex_speed
  apex_speed: 0.087
  lower_bound: table2
  upper_bound: table2
  touchdown_speed_guess: null
stiffness:
  lower: 5
  upper: 80
  guess: 11.48
output:
  dir: runs/table1_slipcop_mu1
