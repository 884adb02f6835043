# SLIP walking at a fixed energy, the setting of Geyer, Seyfarth and Blickhan (2006):
# E = 820 J at m = 80 kg, L0 = 1 m, g = 9.81 m/s^2, so E / (m g L0) = 1.045.
# apex.energy replaces apex.speed (give exactly one): the apex speed follows the apex
# height, xd = sqrt(2 (E - y)). The energy here is the COM's at the apex, xd^2/2 + y; the
# stance spring's k (1 - y)^2/2 (the leg is compressed at the apex) is not included, so
# the whole system energy Geyer et al. fix is larger by that (docs/regions.md).
# At theta0 = 70 deg and apex height 0.98 two gaits exist (k = 19.71 and k = 26.58); the
# guess picks the low-stiffness one. Non-dimensional (lengths / L0, time / sqrt(L0/g)).
model: slip
apex:
  energy: 1.045
  height: 0.98
touchdown_angle_deg: 70.0
stiffness:
  lower: 2
  upper: 120
  guess: 19.7
output:
  dir: runs/geyer_energy
