# The paper's core-flow bin (Christakis et al., §3.1; src/README.md): a flat-bottomed cylinder,
# 0.55 m x 0.77 m, central orifice 0.075 m, binary mixture 2.6 / 5.2 mm at 1000 kg/m^3, angle of
# repose 32 deg, filled segregated (62 % fines on the axis, 32 % at the wall, 60 % overall), 5 deg
# wedge, outflow 2.8e-3 m^3/s. Expected: discharge ~57.6 s (the 32 deg cone geometry), a
# stagnant cone at the angle of repose, outlet fines dropping to ~30 % late in the discharge.
scene: bin_discharge
classes:
  - {name: fine, diameter_m: 2.6e-3}
  - {name: coarse, diameter_m: 5.2e-3}
material:
  bulk_density_kg_m3: 1000.0
  angle_of_repose_deg: 32.0
mesh:
  type: wedge_bin
  diameter_m: 0.55
  height_m: 0.77
  orifice_diameter_m: 0.075
  wedge_angle_deg: 5.0
  # Default resolution 22 x 60 (1320 cells, 12.5 mm x 12.8 mm): runs faster than real time on one
  # core; see the resolution study in cases/README.md.
  nr: 22
  nz: 60
fill:
  axis: [0.62, 0.38]        # mass fractions [fine, coarse] on the axis
  wall: [0.32, 0.68]        # at the wall
  mean: [0.60, 0.40]        # overall: the radial profile exponent is fitted to this
bulk_flow:
  model: kinematic
  outflow: {type: prescribed, volume_rate_m3_s: 2.8e-3}   # full bin, packed bulk volume
  channel_profile: nedderman_tuzun   # w ~ exp(-r^2 / r_o^2) across the orifice columns (or plug)
  avalanche_speed_m_s: 3.0           # surface-layer speed scale [est]
  avalanche_layer_m: 0.04            # surface layer ~10 mean diameters [est]
  avalanche_relax_tan: 0.05          # excess slope for full speed
  avalanche_restore_share: 1.0       # share of the slope-restoring volume moved per step at most
  settling_speed_m_s: 1.0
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
  end_s: 120.0
  output_interval_s: 0.5
  field_times_s: [2.0, 30.0, 60.0]
