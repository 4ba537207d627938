# Dilute-phase pneumatic conveying with impact degradation: the paper's second process
# (Christakis et al. §2.2 and §3.2). Run: granflow run cases/paper_conveyor.yaml --out out/conveyor
#
# From the paper: pipe/bend bore 0.053 m, all bends 90 deg, air 0.041 m3/s at the inlet
# (18.6 m/s), solids 0.61 kg/s, five classes 5.2-3.9, 3.9-2.6, 2.6-1.3, 1.3-0.5, < 0.5 mm
# ("fine dust"), inlet 70 % in 5.2-3.9 mm and 30 % in 2.6-1.3 mm (the late-stage bin outlet).
# The paper expects: particles never reach the air velocity in the short straights, and more than
# 90 % of the outlet mass below 0.5 mm.
#
# LAYOUT [est]: the paper's Figure 1b (straight lengths) is not in the text. This layout is a
# documented choice: a 6 m horizontal pick-up run from the feeder, a 3 m vertical riser, then
# three short horizontal legs, five 90 deg bends of 0.3 m centre-line radius (R/D = 5.7), total
# 18 m of straight pipe. Every straight after a bend (<= 3 m) is much shorter than the acceleration
# length of the coarse class (summary.json: acceleration_length_m, ~17 m to 95 % of its
# equilibrium velocity from the first bend's exit), as the paper states.
#
# MATERIAL [est]: the paper does not name its material. The breakage matrices are regressed from
# cases/data/friable_impact_tests.csv, an ILLUSTRATIVE synthetic table (see its header and
# make_friable_impact_table.py); it is not measured data.
scene: pneumatic_conveyor

classes:   # coarse to fine; diameter_m is the class's representative (geometric-mean) size
  - {name: "5.2-3.9 mm", diameter_m: 4.5033e-3, upper_m: 5.2e-3, lower_m: 3.9e-3}
  - {name: "3.9-2.6 mm", diameter_m: 3.1843e-3, upper_m: 3.9e-3, lower_m: 2.6e-3}
  - {name: "2.6-1.3 mm", diameter_m: 1.8385e-3, upper_m: 2.6e-3, lower_m: 1.3e-3}
  - {name: "1.3-0.5 mm", diameter_m: 0.8062e-3, upper_m: 1.3e-3, lower_m: 0.5e-3}
  - {name: "dust < 0.5 mm", diameter_m: 0.25e-3, upper_m: 0.5e-3, lower_m: 0.0}   # [est] representative dust size

pipe:
  diameter_m: 0.053          # paper §3.2
  roughness_m: 4.5e-5        # [est] commercial steel (Moody chart value); used with friction: colebrook

air:
  volumetric_flow_m3_s: 0.041   # paper §3.2, at the inlet (18.6 m/s)
  temperature_k: 293.15         # [est] 20 C
  inlet_pressure_pa: 125000     # [est] absolute, at the pick-up point: a positive-pressure line
                                # whose outlet comes out near 1 atm (summary: outlet_pressure_pa)
  friction: blasius             # Blasius smooth-pipe factor (Re ~ 8e4, inside its 4e3-1e5 range)
  density_model: isothermal     # ideal gas at constant temperature: the air expands along the line

solids:
  mass_flow_kg_s: 0.61                         # paper §3.2
  inlet_mass_fractions: [0.7, 0.0, 0.3, 0.0, 0.0]   # paper §3.2
  particle_density_kg_m3: 1600   # [est] bulk density 1000 kg/m3 (paper §3.1) at ~0.62 packing
  inlet_velocity_m_s: 1.0        # [est] feed from a rotary valve
  wall_friction: 0.4             # [est] sliding friction, bends and strands
  restitution: 0.5               # [est] normal coefficient of restitution at the bend impact
  friction_factor: 0.002         # [est] dispersed solids-wall friction factor lambda_p
  strand_length_m: 0.5           # [est] e-folding length of the strand after a bend
  strand_drag_factor: 0.5        # [est] drag on a particle inside the strand relative to dispersed

breakage:
  model: impact_table
  impact_table:
    file: data/friable_impact_tests.csv   # ILLUSTRATIVE synthetic data, see its header
    extrapolation: none                   # impact velocity above 40 m/s is an error
    zero_velocity_identity: true          # a zero-velocity impact breaks nothing

pipeline:
  elements:
    - {type: straight, length_m: 6.0, inclination_deg: 0}     # pick-up run from the feeder
    - {type: bend, angle_deg: 90, radius_m: 0.3}              # bend 1: horizontal -> vertical up
    - {type: straight, length_m: 3.0, inclination_deg: 90}    # riser
    - {type: bend, angle_deg: 90, radius_m: 0.3}              # bend 2: vertical -> horizontal
    - {type: straight, length_m: 3.0, inclination_deg: 0}
    - {type: bend, angle_deg: 90, radius_m: 0.3}              # bend 3 (horizontal plane)
    - {type: straight, length_m: 2.5, inclination_deg: 0}
    - {type: bend, angle_deg: 90, radius_m: 0.3}              # bend 4 (horizontal plane)
    - {type: straight, length_m: 2.0, inclination_deg: 0}
    - {type: bend, angle_deg: 90, radius_m: 0.3}              # bend 5 (horizontal plane)
    - {type: straight, length_m: 1.5, inclination_deg: 0}     # into the receiver

numerics:
  max_step_m: 0.005   # RK4 step along the straights; halving it changes velocities by < 1e-9 (tests)

# Design sweep: every combination is one scenario, all marched in one Kokkos parallel_for;
# results in sweep.csv (dust fraction, pressure drop, Rizk saltation margin per scenario).
sweep:
  air_volumetric_flow_m3_s: [0.025, 0.030, 0.035, 0.041, 0.045, 0.050, 0.055, 0.060]
  solids_mass_flow_kg_s: [0.3, 0.61, 0.9, 1.2]
