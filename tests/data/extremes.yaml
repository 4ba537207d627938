# Extremes, run by tests/physics/test_extremes.cpp (ctest label `physics`), one
# gtest per row: `granflow run <case> --out <scratch>/out --quiet --no-figures [--set ...]`.
#
# outcome: bounded_conservative -- exit 0; summary.json's mass_balance_rel_error <= mass_tol
#            (default 1e-9) and every `checks` figure within its min/max (a number, or the name
#            of another summary figure). advect reports min_fraction_seen / max_packing_seen over
#            every step; bin_discharge's per-step guard refuses (exit 3) any negative fraction or
#            overfull cell, so a completed bin run was bounded at every step.
# outcome: refused -- exit `exit` (default 2) with a message naming the case file and every
#            `expect` substring; an input error (exit 2) must leave no output folder.
# `expect` applies to both outcomes (e.g. a warning a bounded run must print).
#
# Rows are built like the hostile-input table's (base + replace/remove/append, then --set), see
# tests/data/hostile_inputs.yaml. Keep each row to a few seconds: the suite runs on 2 cores.
#
# category = the kind of extreme: cfl, empty_next_to_full, zero_mass_class, size_ratio, zero_shear,
# diffusivity, aspect_ratio, volume_ratio, saltation, air_velocity_60, caking_dt, caking_30_days.

bases:
  advect:
    text: |
      scene: advect
      classes:
        - {name: fine, diameter_m: 2.6e-3}
        - {name: coarse, diameter_m: 5.2e-3}
      mesh: {type: box, cells: [32, 32, 1], lower: [0, 0, 0], upper: [1, 1, 0.03125]}
      velocity: {type: rotation, center: [0.5, 0.5, 0.0], omega_rad_s: 6.283185307179586}
      initial:
        background: [0.0, 0.0]
        blobs:
          - {center: [0.5, 0.75, 0.0], radius_m: 0.15, fractions: [0.6, 0.0]}
          - {center: [0.5, 0.75, 0.0], radius_m: 0.075, fractions: [0.2, 0.4]}
      transport: {scheme: muscl, limiter: van_leer, time_integration: ssp_rk2, cfl: 0.8, phi_max: 0.64}
      boundaries:
        xmin: {type: wall}
        xmax: {type: wall}
        ymin: {type: wall}
        ymax: {type: wall}
        zmin: {type: symmetry}
        zmax: {type: symmetry}
      time: {end_s: 0.25, output_interval_s: 0.25}
  advect_channel:
    text: |
      scene: advect
      classes:
        - {name: fine, diameter_m: 2.6e-3}
        - {name: coarse, diameter_m: 5.2e-3}
      mesh: {type: box, cells: [100, 1, 1], lower: [0, 0, 0], upper: [1, 10, 10]}
      velocity: {type: uniform, value_m_s: [1.0, 0.0, 0.0]}
      initial:
        background: [0.1, 0.1]
        blobs:
          - {center: [0.3, 5.0, 5.0], radius_m: 0.1, fractions: [0.32, 0.32]}
      transport: {scheme: muscl, limiter: superbee, time_integration: ssp_rk3, cfl: 0.9, phi_max: 0.64}
      boundaries:
        xmin: {type: inflow, fractions: [0.3, 0.0]}
        xmax: {type: outflow}
      time: {end_s: 0.5, output_interval_s: 0.25}
  bin:
    file: paper_bin.yaml
    set: [mesh.nr=8, mesh.nz=16, time.end_s=20, time.output_interval_s=1, "time.field_times_s=[]"]
  conveyor:
    file: paper_conveyor.yaml
    set: [sweep=null]
  bag:
    file: paper_bag.yaml
    set: [mesh.bulk_cells=40, mesh.first_bulk_cell_m=2e-3, outputs.profiles_csv=false, outputs.fields_hdf5=false]

cases:
  # ---- CFL 0.99 ---------------------------------------------------------------------------------
  - id: advect_cfl_099_muscl_rk2
    category: cfl
    base: advect
    set: [transport.cfl=0.99]
    outcome: bounded_conservative
    mass_tol: 1e-12
    checks: {min_fraction_seen: {min: -1e-12}, max_packing_seen: {max: 0.640000000001}}
  - id: advect_cfl_099_upwind_euler
    category: cfl
    base: advect
    set: [transport.cfl=0.99, transport.scheme=upwind, transport.time_integration=euler]
    outcome: bounded_conservative
    mass_tol: 1e-12
    checks: {min_fraction_seen: {min: -1e-12}, max_packing_seen: {max: 0.640000000001}}
  - id: bin_cfl_099
    category: cfl
    base: bin
    set: [transport.cfl=0.99]
    outcome: refused
    expect: [transport.cfl, "<= 0.7"]
  - id: bin_cfl_07
    category: cfl
    base: bin
    set: [transport.cfl=0.7]
    outcome: bounded_conservative
    checks: {discharged_mass_kg: {min: 0}}

  # ---- empty cells next to full cells ----------------------------------------------------------
  - id: advect_full_blob_in_empty_box
    category: empty_next_to_full
    base: advect
    set: ["initial.blobs=[{center: [0.5, 0.75, 0.0], radius_m: 0.15, fractions: [0.32, 0.32]}]", transport.cfl=0.95]
    outcome: bounded_conservative
    mass_tol: 1e-12
    checks: {min_fraction_seen: {min: -1e-12}, max_packing_seen: {max: 0.640000000001, min: 0.6399}}
  - id: bin_half_full
    category: empty_next_to_full
    base: bin
    set: [fill.level_m=0.3, fill.mean=null]
    outcome: bounded_conservative
    checks: {discharged_mass_kg: {min: 0}}

  # ---- a class with zero mass --------------------------------------------------------------------
  - id: advect_zero_mass_class
    category: zero_mass_class
    base: advect
    set: ["initial.blobs=[{center: [0.5, 0.75, 0.0], radius_m: 0.15, fractions: [0.6, 0.0]}]"]
    outcome: bounded_conservative
    mass_tol: 1e-12
    checks: {min_fraction_seen: {min: -1e-12}, max_packing_seen: {max: 0.640000000001}}
  - id: bin_zero_mass_class
    category: zero_mass_class
    base: bin
    set: ["fill.axis=[1.0, 0.0]", "fill.wall=[1.0, 0.0]", fill.mean=null]
    outcome: bounded_conservative
    checks: {outlet_mass_fraction_by_class.coarse: {max: 1e-12}, outlet_mass_fraction_by_class.fine: {min: 0.999999}}
  - id: conveyor_zero_solids
    category: zero_mass_class
    base: conveyor
    set: [solids.mass_flow_kg_s=0]
    outcome: bounded_conservative
    checks: {dust_fraction_outlet: {min: 0, max: 1}, pressure_drop_pa: {min: 0}}

  # ---- size ratio 1.0001 and 20 --------------------------------------------------------------------
  - id: bin_size_ratio_1_0001
    category: size_ratio
    base: bin
    set: [classes.1.diameter_m=2.60026e-3]
    outcome: bounded_conservative
    checks: {outlet_mass_fraction_by_class.fine: {min: 0, max: 1}, outlet_mass_fraction_by_class.coarse: {min: 0, max: 1}, discharged_mass_kg: {min: 0.5}}
  - id: bin_size_ratio_20
    category: size_ratio
    base: bin
    set: [classes.1.diameter_m=5.2e-2]
    outcome: bounded_conservative
    checks: {outlet_mass_fraction_by_class.fine: {min: 0, max: 1}, outlet_mass_fraction_by_class.coarse: {min: 0, max: 1}, discharged_mass_kg: {min: 0.5}}

  # ---- no shear anywhere ---------------------------------------------------------------------------
  - id: bin_zero_shear
    category: zero_shear
    base: bin
    set: [bulk_flow.outflow.volume_rate_m3_s=1e-15]
    outcome: bounded_conservative
    checks: {discharged_mass_kg: {min: 0, max: 1e-9}}

  - id: advect_zero_velocity
    category: zero_shear
    base: advect
    set: [velocity.omega_rad_s=0]
    outcome: bounded_conservative
    mass_tol: 0
    checks: {min_fraction_seen: {min: 0}, max_packing_seen: {max: 0.6000000000001}, l1_error_vs_exact: {max: 0}}

  # ---- diffusivity 1e6 x default --------------------------------------------------------------------
  - id: bin_diffusivity_1e6
    category: diffusivity
    base: bin
    set: [segregation.diffusion.C_D=42000, time.end_s=0.1, time.output_interval_s=0.05]
    outcome: bounded_conservative
  - id: bag_vapour_diffusivity_1e6
    category: diffusivity
    base: bag
    set: [air.vapour_diffusivity_ref_m2_s=21.78, time.end_s=21600, "outputs.times_s=[0, 21600]"]
    outcome: bounded_conservative
    checks: {min_moisture_percent: {min: 0}, energy_balance_rel_error: {max: 1e-6}, max_caking_strength_pa: {min: 0}}

  # ---- cell aspect ratio 1000, volume ratio 1e6 between neighbours ----------------------------------
  - id: advect_aspect_ratio_1000
    category: aspect_ratio
    base: advect_channel
    outcome: bounded_conservative
    mass_tol: 1e-12
    checks: {min_fraction_seen: {min: -1e-12}, max_packing_seen: {max: 0.640000000001}}
  - id: advect_volume_ratio_1e6
    category: volume_ratio
    base: advect_channel
    set: ["mesh={type: gmsh, file: @DATA@/meshes/graded_volume_ratio_1e6.msh}", time.end_s=2e-5, time.output_interval_s=1e-5, initial.blobs=null]
    outcome: bounded_conservative
    mass_tol: 1e-12
    checks: {min_fraction_seen: {min: -1e-12}, max_packing_seen: {max: 0.640000000001}}
  - id: advect_volume_ratio_1e6_uniform_state
    category: volume_ratio
    base: advect_channel
    set: ["mesh={type: gmsh, file: @DATA@/meshes/alternating_volume_ratio_1e6.msh}", time.end_s=1e-5, time.output_interval_s=1e-5, initial.blobs=null, "boundaries.xmin.fractions=[0.1, 0.1]"]
    outcome: bounded_conservative
    mass_tol: 1e-12
    checks: {min_fraction_seen: {min: 0.0999999999}, max_packing_seen: {max: 0.2000000001}}
  - id: bag_volume_ratio_1e6
    category: volume_ratio
    base: bag
    set: [mesh.bulk_cells=120, mesh.first_bulk_cell_m=1e-9, time.dt_s=10, time.end_s=21600, "outputs.times_s=[0, 21600]"]
    outcome: bounded_conservative
    checks: {min_moisture_percent: {min: 0}, energy_balance_rel_error: {max: 1e-6}, max_caking_strength_pa: {min: 0}}
  # At 60 s the 1 nm cells supersaturate within a step; those steps are retried in halves (counted).
  # Bounded and conservative, but not accurate: the nm cells reach ~42 % moisture (0.09 % at 10 s).
  - id: bag_volume_ratio_1e6_dt_60s
    category: volume_ratio
    base: bag
    set: [mesh.bulk_cells=120, mesh.first_bulk_cell_m=1e-9, time.dt_s=60, time.end_s=21600, "outputs.times_s=[0, 21600]"]
    outcome: bounded_conservative
    expect: ["sub-step halvings were needed at time.dt_s = 60 s"]
    checks: {min_moisture_percent: {min: 0}, energy_balance_rel_error: {max: 1e-6}, max_caking_strength_pa: {min: 0}, step_halvings: {min: 1}, final_time_s: {min: 21600}}
  - id: bag_volume_ratio_1e6_dt_60s_no_halving
    category: volume_ratio
    base: bag
    set: [mesh.bulk_cells=120, mesh.first_bulk_cell_m=1e-9, time.dt_s=60, time.max_step_halvings=0, time.end_s=21600, "outputs.times_s=[0, 21600]"]
    outcome: refused
    exit: 3
    expect: ["time.dt_s = 60 s", "> 1 without condensation", "time step may be too large", "try a smaller time.dt_s"]

  # ---- conveyor air velocity below saltation and at 60 m/s -------------------------------------------
  - id: conveyor_just_below_saltation
    category: saltation
    base: conveyor
    set: [air.volumetric_flow_m3_s=0.03]
    outcome: bounded_conservative
    expect: [below the Rizk saltation velocity]
    checks: {saltation_margin: {max: 0}, dust_fraction_outlet: {min: 0, max: 1}, max_particle_to_air_velocity_ratio: {max: 1}}
  - id: conveyor_far_below_saltation
    category: saltation
    base: conveyor
    set: [air.volumetric_flow_m3_s=0.02]
    outcome: refused
    exit: 3
    expect: [lost all forward velocity, blocked line]
  - id: conveyor_air_60_m_s
    category: air_velocity_60
    base: conveyor
    set: [air.volumetric_flow_m3_s=null, air.velocity_m_s=60]
    outcome: refused
    expect: [breakage.impact_table.file, "outside the breakage table's range", extrapolation is off]
  - id: conveyor_air_60_m_s_extrapolated
    category: air_velocity_60
    base: conveyor
    set: [air.volumetric_flow_m3_s=null, air.velocity_m_s=60, breakage.impact_table.extrapolation=linear]
    outcome: refused
    exit: 3
    expect: [the air flow chokes, isothermal limit]

  # ---- caking: dt of 1 s and 1 h, 30-day runs ----------------------------------------------------------
  - id: bag_dt_1s
    category: caking_dt
    base: bag
    set: [time.dt_s=1]
    outcome: bounded_conservative
    checks: {min_moisture_percent: {min: 0}, energy_balance_rel_error: {max: 1e-6}, max_caking_strength_pa: {min: 0}, steps: {min: 86400}}
  # Hour steps: the positivity limiter of the sorption linearisation keeps X and rho_v >= 0 at any
  # k_m dt (before it, the tangent took X below zero on day 1 at 1 h and around day 25 at 30 min).
  # These runs need no step halving (a step that fails a bound would be retried in halves, counted
  # in step_halvings and warned about).
  - id: bag_dt_1h
    category: caking_dt
    base: bag
    set: [time.dt_s=3600]
    outcome: bounded_conservative
    mass_tol: 1e-12
    checks: {min_moisture_percent: {min: 0}, energy_balance_rel_error: {max: 1e-6}, max_caking_strength_pa: {min: 0}, steps: {min: 24, max: 24}, step_halvings: {max: 0}, final_time_s: {min: 86400}}
  - id: bag_30_days_dt_1h
    category: caking_30_days
    base: bag
    set: [time.dt_s=3600, time.end_s=2592000, "outputs.times_s=[0, 2592000]"]
    outcome: bounded_conservative
    mass_tol: 1e-12
    checks: {min_moisture_percent: {min: 0}, energy_balance_rel_error: {max: 1e-6}, max_caking_strength_pa: {min: 0}, final_time_s: {min: 2592000}}
  - id: bag_30_days_dt_30min
    category: caking_30_days
    base: bag
    set: [time.dt_s=1800, time.end_s=2592000, "outputs.times_s=[0, 2592000]"]
    outcome: bounded_conservative
    mass_tol: 1e-12
    checks: {min_moisture_percent: {min: 0}, energy_balance_rel_error: {max: 1e-6}, max_caking_strength_pa: {min: 0}, final_time_s: {min: 2592000}}
  - id: bag_30_days_dt_30min_4_picard_passes
    category: caking_30_days
    base: bag
    set: [time.dt_s=1800, time.picard_passes=4, time.end_s=2592000, "outputs.times_s=[0, 2592000]"]
    outcome: bounded_conservative
    checks: {min_moisture_percent: {min: 0}, energy_balance_rel_error: {max: 1e-6}, max_caking_strength_pa: {min: 0}, step_halvings: {max: 0}, final_time_s: {min: 2592000}}
  - id: bag_30_days_dt_60s
    category: caking_30_days
    base: bag
    set: [time.dt_s=60, time.end_s=2592000, "outputs.times_s=[0, 2592000]"]
    outcome: bounded_conservative
    checks: {min_moisture_percent: {min: 0}, energy_balance_rel_error: {max: 1e-6}, max_caking_strength_pa: {min: 0}, final_time_s: {min: 2592000}}
