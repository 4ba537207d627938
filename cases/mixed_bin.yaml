# A well-mixed binary in a small flat-bottomed bin (the check of the core-flow segregation
# signature): 2 / 4 mm at 1000 kg/m^3, 50/50 by mass everywhere, 0.2 m x 0.3 m cylinder, central
# orifice 32 mm (8 coarse diameters), 30 deg angle of repose, Beverloo outflow, 5 deg wedge.
# Expected (DEM of such bins): coarse-enriched outflow while the crater forms, a fines-enriched
# residue at the angle of repose.
scene: bin_discharge
classes:
  - {name: fine, diameter_m: 2.0e-3}
  - {name: coarse, diameter_m: 4.0e-3}
material:
  bulk_density_kg_m3: 1000.0
  angle_of_repose_deg: 30.0
mesh:
  type: wedge_bin
  diameter_m: 0.2
  height_m: 0.3
  orifice_diameter_m: 0.032
  wedge_angle_deg: 5.0
  nr: 20
  nz: 60
fill:
  axis: [0.5, 0.5]
  wall: [0.5, 0.5]
bulk_flow:
  model: kinematic
  outflow: {type: beverloo}
segregation:
  percolation: {enabled: true, C_S: 0.26}
  shear_induced: {enabled: true, C_K: 1.0}
  diffusion: {enabled: true, C_D: 0.042}
transport:
  scheme: muscl                # composition reconstruction (the solids flux stays upwind)
  limiter: van_leer
  time_integration: euler
  cfl: 0.5
  phi_max: 0.64
time:
  end_s: 60.0
  output_interval_s: 0.1
  field_times_s: []
