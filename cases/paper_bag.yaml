# Moisture-migration caking of granulated sugar stored in a polyethylene bag (Christakis et al. §3.3, Figure 5):
# a 0.6 m strip from the bag-air interface (x = 0) to the centre of a 1.2 m bag, the first 5 mm
# being the polyethylene wall; 24 h with the ambient first at 40 C, then 10 C (instantaneous
# switch); impermeable bag (total water constant); initial equilibrium at 18 C and 0.068 % moisture.
scene: bag_storage

material:
  file: materials/sugar.yaml
  # particle_diameter_m: 5.0e-4     # overrides the material file (process chain: conveyor outlet PSD)

geometry:
  length_m: 0.6            # bag radius: bag-air interface to centre (Christakis et al. §3.3)
  wall_thickness_m: 0.005  # polyethylene lining (Christakis et al. §3.3)
  cross_section_m2: 1.0    # strip cross-section (results are per unit area)

mesh:
  type: strip
  wall_cells: 5               # 1 mm cells across the wall
  bulk_cells: 120             # graded: 1 mm at the wall growing to ~13 mm at the centre
  bulk_grading: geometric
  first_bulk_cell_m: 1.0e-3

bed:
  voidage: 0.44              # Christakis et al. §3.3

wall:                        # LDPE (typical handbook values [est])
  conductivity_w_mk: 0.33
  density_kg_m3: 920
  specific_heat_j_kgk: 1900

initial:
  temperature_c: 18          # Christakis et al. §3.3
  moisture_percent: 0.068    # Christakis et al. §3.3 (kg water per kg solid, in %)

boundaries:
  xmin:                      # outer bag surface
    heat: film
    # Natural convection (~3-5 W/m^2K) plus linearised long-wave radiation (~5-6 W/m^2K) [est].
    film_coefficient_w_m2k: 10
    moisture: closed
    ambient:
      type: square
      high_c: 40
      low_c: 10
      period_s: 86400
      first_phase_fraction: 0.5
      start: high
  xmax:                      # bag centre: symmetry
    heat: adiabatic
  sides:                     # top/bottom of the strip: impermeable and adiabatic (Christakis et al. §3.3)
    heat: adiabatic

time:
  end_s: 86400
  dt_s: 60
  picard_passes: 2

outputs:
  times_s: [0, 10800, 21600, 43200, 54000, 64800, 86400]
