# Paper Table 1, SLIP column: apex speed 0.335, apex height 0.986, theta0 = 76.33 deg,
# x = yd = 0 at apex. Non-dimensional (lengths / L0, time / sqrt(L0/g)).
# Two SLIP gaits exist here (k = 28.56 and k = 53.12); the stiffness guess picks the
# paper's low-stiffness one (paper: k = 28.67).
model: slip
apex:
  speed: 0.335
  height: 0.986
touchdown_angle_deg: 76.33
stiffness:
  lower: 5
  upper: 80
  guess: 28.67
output:
  dir: runs/table1_slip
