# The first case to run: a segregated blob of two size classes (fines in the upper half, coarse in
# the lower half) carried once around a square by solid-body rotation. The exact solution after
# one revolution is the initial field; summary.json reports the L1 error against it.
scene: advect
classes:
  - {name: fine, diameter_m: 2.6e-3}
  - {name: coarse, diameter_m: 5.2e-3}
mesh:
  type: box
  cells: [4, 4, 1]
  lower: [0.0, 0.0, 0.0]
  upper: [1.0, 1.0, 0.0125]
velocity:
  type: rotation
  center: [0.5, 0.5, 0.0]
  omega_rad_s: 6.283185307179586   # one revolution per second
initial:
  background: [0.0, 0.0]
  blobs:
    - {center: [0.5, 0.75, 0.0], radius_m: 0.15, fractions: [0.6, 0.0]}
    - {center: [0.5, 0.75, 0.0], radius_m: 0.075, fractions: [0.2, 0.4]}
transport:
  scheme: muscl
  limiter: van_leer
  time_integration: ssp_rk2
  cfl: 0.8
  phi_max: 0.64
boundaries:
  xmin: {type: wall}
  xmax: {type: wall}
  ymin: {type: wall}
  ymax: {type: wall}
  zmin: {type: symmetry}
  zmax: {type: symmetry}
time:
  end_s: 1.0
  output_interval_s: 0.1
