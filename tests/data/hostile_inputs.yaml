# Hostile inputs (issue 8, part 4), run by tests/unit/test_hostile_inputs.cpp through the real
# binary as `granflow run <case> --out <scratch>/out_<id> --quiet --no-figures [--set ...]`.
#
# Each row must exit with `exit` (default 2 = input error; 4 = output error), never a signal, a
# hang or "internal error"; its message must contain the case file's path (unless names_case:
# false) and every `expect` substring, and none of the `reject` substrings (text of a file the
# message must not quote); and the output folder must not be created (or, with
# preexisting_out / out_is_file, must be left byte for byte as it was).
#
# A row's case is `text` (the whole file), or `base` edited by `replace: [[old, new], ...]`
# (each `old` must occur in the base), `remove: [snippet, ...]`, `append: text`, in that order;
# then the base's `set` and the row's `set` are passed as --set overrides, and `args` verbatim.
# `case_path` runs a given path instead of writing a file. Placeholders: @DATA@ (tests/data),
# @CASES@ (cases/), @SCRATCH@ (the scratch folder; it links every entry of cases/, so the shipped
# relative paths resolve), @CASE@ (in expect: the case file's path).
#
# Categories (each must occur): syntax, type, unknown_key, nonfinite, size (negative/zero/out of
# range), fractions, geometry, mesh_file, mesh_cell, memory, data_file, command_line, output.
# Mesh fixtures in tests/data/meshes/ are written by tests/data/make_test_meshes.py.
#
# To add a row: append an entry below with a new id, run `ctest --test-dir <build> -R HostileInputs`.

bases:
  advect:
    text: |
      scene: advect
      classes:
        - {name: fine, diameter_m: 2.6e-3}
        - {name: coarse, diameter_m: 5.2e-3}
      mesh: {type: box, cells: [8, 8, 1], lower: [0, 0, 0], upper: [1, 1, 0.125]}
      velocity: {type: uniform, value_m_s: [1.0, 0.0, 0.0]}
      initial:
        background: [0.1, 0.2]
        blobs:
          - {center: [0.5, 0.5, 0.0], radius_m: 0.2, fractions: [0.3, 0.3]}
      boundaries:
        xmin: {type: inflow, fractions: [0.2, 0.2]}
        xmax: {type: outflow}
      time: {end_s: 0.05, output_interval_s: 0.05}
  advect_gmsh:
    text: |
      scene: advect
      classes:
        - {name: fine, diameter_m: 2.6e-3}
        - {name: coarse, diameter_m: 5.2e-3}
      mesh: {type: gmsh, file: @DATA@/meshes/good_block.msh}
      velocity: {type: uniform, value_m_s: [1.0, 0.0, 0.0]}
      initial:
        background: [0.1, 0.2]
      boundaries:
        xmin: {type: inflow, fractions: [0.2, 0.2]}
        xmax: {type: outflow}
      time: {end_s: 0.05, output_interval_s: 0.05}
  bin:
    file: paper_bin.yaml
    set: [mesh.nr=6, mesh.nz=12, time.end_s=0.5]
  bin_gmsh:
    text: |
      scene: bin_discharge
      classes:
        - {name: fine, diameter_m: 2.6e-3}
        - {name: coarse, diameter_m: 5.2e-3}
      # A layered hopper (the kinematic model needs columns of cells), meshed once by
      #   gmsh -3 -format msh41 cases/meshes/conical_hopper.geo -o tests/data/bin_hopper_layers.msh -nt 1
      #     -setnumber n_core 2 -setnumber n_ring 2 -setnumber n_cone 4 -setnumber n_cyl 2
      mesh: {type: gmsh, file: @DATA@/bin_hopper_layers.msh, diameter_m: 0.55, height_m: 1.2,
             orifice_diameter_m: 0.075}
      fill: {axis: [0.62, 0.38], wall: [0.32, 0.68]}
      bulk_flow: {outflow: {type: prescribed, volume_rate_m3_s: 2.8e-3}}
      transport: {scheme: upwind, time_integration: euler, cfl: 0.5}
      time: {end_s: 0.5}
  conveyor:
    file: paper_conveyor.yaml
    set: [sweep=null]
  bag:
    file: paper_bag.yaml
    set: [time.end_s=3600, "outputs.times_s=[0, 3600]"]
  chain:
    file: process_chain.yaml
  hopper:
    file: conical_hopper.yaml
    set: [mesh.geo_parameters.n_core=2, mesh.geo_parameters.n_ring=2, mesh.geo_parameters.n_cone=4, mesh.geo_parameters.n_cyl=2, time.end_s=0.5]

cases:
  # ---- advect: the 29 rows that were inline in test_case_errors.cpp --------------------------
  - {id: yaml_syntax_error, category: syntax, base: advect, replace: [["cells: [8, 8, 1]", "cells: [8, 8, 1"]], expect: [YAML syntax error at line]}
  - {id: unknown_top_level_key, category: unknown_key, base: advect, append: "tiem: {end_s: 1}\n", expect: ["did you mean 'time'"]}
  - {id: unknown_nested_key, category: unknown_key, base: advect, replace: [["end_s: 0.05", "end_s: 0.05, ouput_interval_s: 1"]], expect: [time.ouput_interval_s]}
  - {id: text_for_number, category: type, base: advect, replace: [["end_s: 0.05", "end_s: soon"]], expect: [time.end_s, "must be a number"]}
  - {id: list_for_mapping, category: type, base: advect, replace: [["time: {end_s: 0.05, output_interval_s: 0.05}", "time: [1, 2]"]], expect: ["'time'", mapping]}
  - {id: negative_diameter, category: size, base: advect, replace: [["diameter_m: 2.6e-3", "diameter_m: -2.6e-3"]], expect: [classes.0.diameter_m]}
  - {id: zero_diameter, category: size, base: advect, replace: [["diameter_m: 5.2e-3", "diameter_m: 0"]], expect: [classes.1.diameter_m]}
  - {id: blob_fractions_over_1, category: fractions, base: advect, replace: [["fractions: [0.3, 0.3]", "fractions: [0.7, 0.6]"]], expect: [initial.blobs.0.fractions, "sum to 1.3"]}
  - {id: inflow_above_packing, category: fractions, base: advect, replace: [["fractions: [0.2, 0.2]", "fractions: [0.4, 0.4]"]], expect: [boundaries.xmin.fractions, phi_max]}
  - {id: wrong_number_of_fractions, category: fractions, base: advect, replace: [["background: [0.1, 0.2]", "background: [0.1]"]], expect: [initial.background, "needs exactly 2"]}
  - {id: zero_cells, category: size, base: advect, replace: [["cells: [8, 8, 1]", "cells: [0, 8, 1]"]], expect: [mesh.cells]}
  - {id: non_integer_cells, category: type, base: advect, replace: [["cells: [8, 8, 1]", "cells: [8.5, 8, 1]"]], expect: [mesh.cells, integers]}
  - {id: inverted_box, category: geometry, base: advect, replace: [["upper: [1, 1, 0.125]", "upper: [-1, 1, 0.125]"]], expect: [mesh.upper]}
  - {id: missing_mesh_file, category: mesh_file, base: advect, replace: [["mesh: {type: box, cells: [8, 8, 1], lower: [0, 0, 0], upper: [1, 1, 0.125]}", "mesh: {type: gmsh, file: no_such_mesh.msh}"]], expect: [mesh.file, does not exist]}
  - {id: nan_literal, category: nonfinite, base: advect, replace: [["end_s: 0.05", "end_s: .nan"]], expect: [time.end_s, finite]}
  - {id: inf_literal, category: nonfinite, base: advect, replace: [["radius_m: 0.2", "radius_m: .inf"]], expect: [initial.blobs.0.radius_m, finite]}
  - {id: unknown_scene, category: unknown_key, base: advect, replace: [["scene: advect", "scene: advection"]], expect: ["did you mean 'advect'"]}
  - {id: unknown_patch, category: unknown_key, base: advect, replace: [["xmax: {type: outflow}", "xmaxx: {type: outflow}"]], expect: ["did you mean 'xmax'"]}
  - {id: unknown_boundary_type, category: unknown_key, base: advect, replace: [["xmax: {type: outflow}", "xmax: {type: outlet}"]], expect: [boundaries.xmax.type]}
  - {id: duplicate_class_name, category: unknown_key, base: advect, replace: [["name: coarse", "name: fine"]], expect: [classes.1.name, used twice]}
  - {id: cfl_above_1, category: size, base: advect, append: "transport: {cfl: 1.5}\n", expect: [transport.cfl]}
  - {id: phi_max_of_1, category: size, base: advect, append: "transport: {phi_max: 1.0}\n", expect: [transport.phi_max]}
  - {id: unknown_limiter, category: unknown_key, base: advect, append: "transport: {limiter: vanleer}\n", expect: ["did you mean 'van_leer'"]}
  - {id: negative_end_time, category: size, base: advect, replace: [["end_s: 0.05", "end_s: -1"]], expect: [time.end_s]}
  - {id: huge_box_above_rank_limit, category: memory, base: advect, replace: [["cells: [8, 8, 1]", "cells: [100000, 100000, 1000]"]], expect: [mesh.cells, "estimated", GB, "2^31"]}
  - {id: box_larger_than_memory, category: memory, base: advect, replace: [["cells: [8, 8, 1]", "cells: [1000, 1000, 1000]"]], expect: [mesh.cells, "GB, but this machine has"]}
  - {id: not_a_mapping, category: type, text: "- just\n- a list\n", expect: [must be a YAML mapping]}
  - {id: empty_file, category: syntax, text: "", expect: [must be a YAML mapping]}
  - {id: missing_required_section, category: unknown_key, base: advect, remove: ["velocity: {type: uniform, value_m_s: [1.0, 0.0, 0.0]}\n"], expect: ["'velocity'", required section is missing]}

  # ---- advect: more syntax, types and values ---------------------------------------------------
  - {id: tab_indentation, category: syntax, base: advect, replace: [["  - {name: coarse", "\t- {name: coarse"]], expect: [YAML syntax error at line 4]}
  - {id: duplicate_yaml_key, category: syntax, base: advect, append: "time: {end_s: 1}\n", expect: ["key 'time' appears twice (lines 14 and 15)"]}
  - {id: duplicate_nested_key, category: syntax, base: advect, replace: [["end_s: 0.05,", "end_s: 0.05, end_s: 5,"]], expect: ["key 'time.end_s' appears twice"]}
  - {id: binary_case_file, category: syntax, text: "scene: advect\n\0\x01\x02", expect: [binary]}
  - {id: mapping_for_number, category: type, base: advect, replace: [["radius_m: 0.2", "radius_m: {value: 0.2}"]], expect: [initial.blobs.0.radius_m, number]}
  - {id: text_in_number_list, category: type, base: advect, replace: [["value_m_s: [1.0, 0.0, 0.0]", "value_m_s: [1.0, zero, 0.0]"]], expect: [velocity.value_m_s, entry 1]}
  - {id: nan_in_number_list, category: nonfinite, base: advect, replace: [["value_m_s: [1.0, 0.0, 0.0]", "value_m_s: [.nan, 0.0, 0.0]"]], expect: [velocity.value_m_s, finite]}
  - {id: negative_inf_lower, category: nonfinite, base: advect, replace: [["lower: [0, 0, 0]", "lower: [-.inf, 0, 0]"]], expect: [mesh.lower, finite]}
  - {id: nan_via_set, category: nonfinite, base: advect, set: [transport.cfl=.nan], expect: [transport.cfl, finite]}
  - {id: negative_fraction, category: fractions, base: advect, replace: [["background: [0.1, 0.2]", "background: [-0.1, 0.2]"]], expect: [initial.background, "entry 0"]}
  - {id: blob_radius_zero, category: size, base: advect, replace: [["radius_m: 0.2", "radius_m: 0"]], expect: [initial.blobs.0.radius_m]}
  - {id: huge_line_mesh, category: memory, base: advect, replace: [["mesh: {type: box, cells: [8, 8, 1], lower: [0, 0, 0], upper: [1, 1, 0.125]}", "mesh: {type: line, cells: 100000000, x1: 1}"]], expect: [mesh.cells, "estimated", "GB, but this machine has"]}

  # ---- command line and output folder ---------------------------------------------------------
  - {id: set_without_value, category: command_line, base: advect, set: [time.end_s], expect: ["--set 'time.end_s'", key.path=value]}
  - {id: set_unknown_key, category: command_line, base: advect, set: [time.ned_s=1], expect: [time.ned_s, "did you mean 'time.end_s'"]}
  - {id: set_index_outside_list, category: command_line, base: advect, set: [classes.5.diameter_m=1], expect: [classes.5.diameter_m, outside the list]}
  - {id: set_invalid_yaml_value, category: command_line, base: advect, set: ["time.end_s=[1,"], expect: ["--set 'time.end_s'", not valid YAML]}
  - {id: missing_case_file, category: command_line, case_path: "@SCRATCH@/no_such_case.yaml", expect: [cannot open the case file]}
  - {id: bad_case_into_previous_run, category: output, base: advect, replace: [["end_s: 0.05", "end_s: soon"]], preexisting_out: true, args: [--overwrite], expect: [time.end_s]}
  - {id: out_is_a_file, category: output, base: advect, out_is_file: true, exit: 4, names_case: false, expect: [exists and is not a folder]}

  # ---- Gmsh meshes (advect on a 4 x 2 x 1 hex block) --------------------------------------------
  - {id: gmsh_truncated, category: mesh_file, base: advect_gmsh, replace: [[good_block.msh, truncated.msh]], expect: [mesh.file, truncated.msh, truncated]}
  - {id: gmsh_truncated_header, category: mesh_file, base: advect_gmsh, replace: [[good_block.msh, truncated_header.msh]], expect: [mesh.file, truncated_header.msh, "cannot fit"]}
  - {id: gmsh_empty_file, category: mesh_file, base: advect_gmsh, replace: [[good_block.msh, empty.msh]], expect: [mesh.file, empty.msh, empty file]}
  - {id: gmsh_is_a_folder, category: mesh_file, base: advect_gmsh, replace: [["@DATA@/meshes/good_block.msh", "@DATA@/meshes"]], expect: [mesh.file, is a folder]}
  - {id: gmsh_not_a_mesh, category: mesh_file, base: advect_gmsh, replace: [["@DATA@/meshes/good_block.msh", "@DATA@/make_test_meshes.py"]], expect: [mesh.file, not a Gmsh .msh file]}
  - {id: gmsh_legacy_format, category: mesh_file, base: advect_gmsh, replace: [[good_block.msh, format_22.msh]], expect: [format_22.msh, version 2.2]}
  - {id: gmsh_surface_only, category: mesh_file, base: advect_gmsh, replace: [[good_block.msh, surface_only.msh]], expect: [surface_only.msh, no 3D elements]}
  - {id: gmsh_missing_node, category: mesh_file, base: advect_gmsh, replace: [[good_block.msh, missing_node.msh]], expect: [missing_node.msh, node 999]}
  - {id: gmsh_nan_coordinate, category: nonfinite, base: advect_gmsh, replace: [[good_block.msh, nan_node.msh]], expect: [nan_node.msh, coordinates of node 5, not finite]}
  - {id: gmsh_inverted_cell, category: mesh_cell, base: advect_gmsh, replace: [[good_block.msh, inverted_cell.msh]], expect: [mesh, inverted_cell.msh, "cell ", inverted]}
  - {id: gmsh_duplicate_cell, category: mesh_cell, base: advect_gmsh, replace: [[good_block.msh, duplicate_cell.msh]], expect: [mesh, duplicate_cell.msh, shared by 3 cells]}
  - {id: gmsh_duplicate_boundary_face, category: mesh_cell, base: advect_gmsh, replace: [[good_block.msh, duplicate_face.msh]], expect: [mesh, duplicate_face.msh, tagged twice]}
  - {id: gmsh_unknown_patch, category: unknown_key, base: advect_gmsh, replace: [["xmax: {type: outflow}", "outlet: {type: outflow}"]], expect: [boundaries.outlet, "no patch named 'outlet'"]}

  # ---- bin_discharge -----------------------------------------------------------------------------
  - {id: bin_orifice_wider_than_bin, category: geometry, base: bin, set: [mesh.orifice_diameter_m=0.6], expect: [mesh.orifice_diameter_m, must be smaller than the bin diameter]}
  - {id: bin_orifice_equal_to_bin, category: geometry, base: bin, set: [mesh.orifice_diameter_m=0.55], expect: [mesh.orifice_diameter_m]}
  - {id: bin_gmsh_orifice_wider_than_bin, category: geometry, base: bin_gmsh, set: [mesh.orifice_diameter_m=0.6], expect: [mesh.orifice_diameter_m, smaller than the bin]}
  - {id: bin_gmsh_tetrahedra_not_layered, category: mesh_file, base: bin_gmsh, set: ["mesh.file=@DATA@/bin_cylinder_tets.msh"], expect: [bulk_flow, "layered bin mesh"]}
  - {id: bin_gmsh_without_geometry, category: unknown_key, base: bin_gmsh, set: [mesh.height_m=null], expect: [mesh.height_m, required]}
  - {id: bin_fill_not_summing_to_1, category: fractions, base: bin, set: ["fill.axis=[0.5, 0.4]"], expect: [fill.axis, "must sum to 1", "0.9"]}
  - {id: bin_fill_mean_unreachable, category: fractions, base: bin, set: ["fill.mean=[0.9, 0.1]"], expect: [fill.mean, cannot be reached]}
  - {id: bin_fill_above_bin, category: geometry, base: bin, set: [fill.level_m=2], expect: [fill.level_m]}
  - {id: bin_negative_diameter, category: size, base: bin, set: [mesh.diameter_m=-0.55], expect: [mesh.diameter_m]}
  - {id: bin_nr_orifice_not_below_nr, category: size, base: bin, set: [mesh.nr_orifice=6], expect: [mesh.nr_orifice]}
  - {id: bin_box_mesh, category: type, base: bin, set: ["mesh={type: box, cells: [4, 4, 4], upper: [1, 1, 1]}"], expect: [mesh.type, needs a bin mesh]}
  - {id: bin_outlet_patch_in_the_roof, category: geometry, base: bin, set: [bulk_flow.outlet_patch=top], expect: [bulk_flow.outlet_patch, does not face downwards]}
  - {id: bin_unknown_outlet_patch, category: unknown_key, base: bin, set: [bulk_flow.outlet_patch=orifise], expect: [bulk_flow.outlet_patch, orifise]}
  - {id: bin_beverloo_orifice_too_small, category: geometry, base: bin, set: ["bulk_flow.outflow={type: beverloo, particle_diameter_m: 0.1}"], expect: [bulk_flow.outflow.k, Beverloo]}
  - {id: bin_repose_90, category: size, base: bin, set: [material.angle_of_repose_deg=90], expect: [material.angle_of_repose_deg]}
  - {id: bin_cfl_above_bulk_share, category: size, base: bin, set: [transport.cfl=0.99], expect: [transport.cfl, "<= 0.7"]}
  - {id: bin_huge_wedge, category: memory, base: bin, set: [mesh.nr=100000, mesh.nz=1000000], expect: [mesh.nr, estimated, GB]}
  - {id: bin_huge_cylinder, category: memory, base: bin, set: [mesh.type=cylinder_bin, mesh.n_core=20000, mesh.nz=100000, mesh.wedge_angle_deg=null, mesh.nr=null], expect: [mesh.n_core, estimated, GB]}

  # ---- pneumatic_conveyor -----------------------------------------------------------------------
  - {id: conveyor_fractions_not_summing_to_1, category: fractions, base: conveyor, set: ["solids.inlet_mass_fractions=[0.7, 0.0, 0.2, 0.0, 0.0]"], expect: [solids.inlet_mass_fractions, sum to 0.9]}
  - {id: conveyor_flow_and_velocity, category: unknown_key, base: conveyor, set: [air.velocity_m_s=18], expect: [air.volumetric_flow_m3_s, exactly one]}
  - {id: conveyor_classes_not_contiguous, category: geometry, base: conveyor, set: [classes.1.upper_m=4.0e-3], expect: [classes.1.upper_m, contiguous]}
  - {id: conveyor_zero_pipe_diameter, category: size, base: conveyor, set: [pipe.diameter_m=0], expect: [pipe.diameter_m]}
  - {id: conveyor_nan_length, category: nonfinite, base: conveyor, set: [pipeline.elements.0.length_m=.nan], expect: [pipeline.elements.0.length_m, finite]}
  - {id: conveyor_elements_not_a_list, category: type, base: conveyor, set: [pipeline.elements=straight], expect: [pipeline.elements, must be a list]}
  - {id: conveyor_unknown_breakage_model, category: unknown_key, base: conveyor, set: [breakage.model=vogel], expect: [breakage.model, vogel_peukert]}
  - {id: conveyor_missing_impact_table, category: data_file, base: conveyor, set: [breakage.impact_table.file=data/no_such_table.csv], expect: [breakage.impact_table.file, does not exist]}
  - {id: conveyor_corrupt_impact_table, category: data_file, base: conveyor, set: [breakage.impact_table.file=@DATA@/hostile/impact_table_bad_row.csv], expect: [breakage.impact_table.file, "impact_table_bad_row.csv:18", not a number]}
  - {id: conveyor_tiny_march_step, category: memory, base: conveyor, set: [numerics.max_step_m=1e-9], expect: [numerics.max_step_m, stations, GB]}

  # ---- bag_storage --------------------------------------------------------------------------------
  - {id: bag_wall_thicker_than_bag, category: geometry, base: bag, set: [geometry.wall_thickness_m=0.7], expect: [geometry.wall_thickness_m, smaller than length_m]}
  - {id: bag_missing_material_file, category: data_file, base: bag, set: [material.file=materials/no_such.yaml], expect: [material.file, does not exist]}
  - {id: bag_corrupt_material_file, category: data_file, base: bag, set: [material.file=@DATA@/hostile/material_nan.yaml], expect: [material.file, material_nan.yaml, sorption.k_ref, finite]}
  - {id: bag_material_unknown_key, category: unknown_key, base: bag, set: [material.file=@DATA@/hostile/material_typo.yaml], expect: [material.file, material_typo.yaml, "bridges.contact_fraction", missing]}
  - {id: bag_first_cell_too_large, category: size, base: bag, set: [mesh.first_bulk_cell_m=0.1], expect: [mesh.first_bulk_cell_m]}
  - {id: bag_huge_strip, category: memory, base: bag, set: [mesh.bulk_cells=100000000], expect: [mesh.bulk_cells, estimated, GB]}
  - {id: bag_unknown_patch, category: unknown_key, base: bag, set: ["boundaries.centre={heat: adiabatic}"], expect: [boundaries.centre, no patch of that name]}
  - {id: bag_unknown_ambient, category: unknown_key, base: bag, set: [boundaries.xmin.ambient.type=cosine], expect: [boundaries.xmin.ambient.type]}
  - {id: bag_output_time_after_end, category: size, base: bag, set: ["outputs.times_s=[0, 7200]"], expect: [outputs.times_s]}
  - {id: bag_voidage_1, category: size, base: bag, set: [bed.voidage=1], expect: [bed.voidage]}
  - {id: bag_zero_dt, category: size, base: bag, set: [time.dt_s=0], expect: [time.dt_s]}
  - {id: bag_psd_not_summing_to_1, category: fractions, base: bag, set: ["material.size_distribution={diameters_m: [1e-3, 5e-4], mass_fractions: [0.5, 0.4]}"], expect: [material.size_distribution.mass_fractions, sum to 1]}
  - {id: bag_series_times_not_increasing, category: size, base: bag, set: ["boundaries.xmin.ambient={type: series, times_s: [0, 100, 50], temperatures_c: [10, 20, 30]}"], expect: [boundaries.xmin.ambient.times_s, increase]}

  # ---- process_chain ------------------------------------------------------------------------------
  - {id: chain_missing_stage_case, category: data_file, base: chain, set: [stages.bin.case=no_such_bin.yaml], expect: [stages.bin.case, does not exist]}
  - {id: chain_stage_of_wrong_scene, category: type, base: chain, set: [stages.bin.case=paper_bag.yaml], expect: [stages.bin.case, bag_storage]}
  - {id: chain_stage_override_typo, category: unknown_key, base: chain, set: [stages.bin.set.mesh.nrr=4], expect: ["stage 'stages.bin'", paper_bin.yaml, "did you mean 'mesh.nr'"]}
  - {id: chain_stage_override_bad_value, category: fractions, base: chain, set: ["stages.conveyor.set.solids.inlet_mass_fractions=[0.5, 0.0, 0.3, 0.0, 0.0]"], expect: ["stage 'stages.conveyor'", solids.inlet_mass_fractions, sum to 0.8]}
  - {id: chain_no_stages, category: unknown_key, base: chain, set: ["stages={}"], expect: [stages]}
  # ---- conical hopper: a .geo meshed by the gmsh program at run time --------------------------
  - {id: hopper_gmsh_not_found, category: mesh_file, base: hopper, set: [mesh.gmsh_executable=/no/such/gmsh], expect: [mesh.file, conical_hopper.geo, "'/no/such/gmsh' was not found", install]}
  - {id: hopper_geo_rejects_parameter, category: geometry, base: hopper, set: [mesh.geo_parameters.H_cone=-1], expect: [mesh.file, gmsh could not mesh, "H_cone > 0"]}
  - {id: hopper_geo_parameter_name, category: type, base: hopper, set: [mesh.geo_parameters.2x=1], expect: [mesh.geo_parameters.2x, Gmsh constant name]}
  - {id: hopper_geo_parameter_not_a_number, category: type, base: hopper, set: [mesh.geo_parameters.n_core=many], expect: [mesh.geo_parameters.n_core, must be a number]}
  - {id: hopper_outlet_does_not_fit, category: geometry, base: hopper, set: [mesh.orifice_diameter_m=0.05], expect: [mesh.orifice_diameter_m, does not fit]}
  - {id: hopper_wall_friction_out_of_range, category: size, base: hopper, set: [material.wall_friction_angle_deg=75], expect: [material.wall_friction_angle_deg]}
  - {id: msh_with_geo_parameters, category: unknown_key, base: bin_gmsh, set: ["mesh.geo_parameters={n_core: 2}"], expect: [mesh.geo_parameters, .geo mesh.file only]}

  # ---- issue 16: readers, YAML, names (root causes 4, 5, 6, 9) ----------------------------------
  # Every input file is opened by src/core/input_file.cpp: a regular file (symlinks followed), within
  # its kind's size limit. FIFOs, oversized files and the run-and-restart of a > 64 KiB resolved case
  # are tests/unit/test_hostile_files.cpp.
  - {id: r2_case_is_dev_zero, category: data_file, case_path: /dev/zero, expect: [/dev/zero, character device]}
  - {id: r2_case_is_folder, category: data_file, case_path: "@DATA@/hostile", expect: [hostile, is a folder]}
  - {id: r2_material_dev_zero, category: data_file, base: bag, set: [material.file=/dev/zero], expect: [material.file, /dev/zero, character device]}
  - {id: r2_impact_table_dev_zero, category: data_file, base: conveyor, set: [breakage.impact_table.file=/dev/zero], expect: [breakage.impact_table.file, character device]}
  - {id: r2_stage_case_dev_zero, category: data_file, base: chain, set: [stages.bin.case=/dev/zero], expect: [stages.bin.case, character device]}
  - {id: r2_mesh_dev_zero, category: mesh_file, base: advect_gmsh, set: [mesh.file=/dev/zero], expect: [mesh.file, character device]}
  # YAML (src/io/case.cpp parse_yaml_text): one bounded walk (depth 64, 1,000,000 nodes with aliases
  # expanded) before anything else reads the tree; one document; text keys; UTF-8.
  - {id: r2_yaml_self_alias, category: syntax, base: advect, append: "extra: &a {b: *a}\n", expect: [nested deeper than 64 levels, line 15]}
  - {id: r2_yaml_alias_bomb, category: memory, base: advect, append: "lol0: &l0 [x, x, x, x, x, x, x, x, x, x]\nlol1: &l1 [*l0, *l0, *l0, *l0, *l0, *l0, *l0, *l0, *l0, *l0]\nlol2: &l2 [*l1, *l1, *l1, *l1, *l1, *l1, *l1, *l1, *l1, *l1]\nlol3: &l3 [*l2, *l2, *l2, *l2, *l2, *l2, *l2, *l2, *l2, *l2]\nlol4: &l4 [*l3, *l3, *l3, *l3, *l3, *l3, *l3, *l3, *l3, *l3]\nlol5: &l5 [*l4, *l4, *l4, *l4, *l4, *l4, *l4, *l4, *l4, *l4]\nlol6: &l6 [*l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5]\nlol7: &l7 [*l6, *l6, *l6, *l6, *l6, *l6, *l6, *l6, *l6, *l6]\nlol8: &l8 [*l7, *l7, *l7, *l7, *l7, *l7, *l7, *l7, *l7, *l7]\nlol9: &l9 [*l8, *l8, *l8, *l8, *l8, *l8, *l8, *l8, *l8, *l8]\n", expect: [1000000 YAML nodes once aliases are expanded]}
  - {id: r2_yaml_complex_key, category: syntax, base: advect, append: "? [a, b]\n: 1\n", expect: [key at line 15, complex key, keys must be plain text]}
  - {id: r2_yaml_second_document, category: syntax, base: advect, append: "---\nscene: bin_discharge\n", expect: [2 YAML documents, a file holds exactly one]}
  - {id: r2_yaml_not_utf8, category: syntax, case_path: "@DATA@/hostile/case_latin1.yaml", expect: [not UTF-8, line 3, byte column 6]}
  - {id: r2_material_alias_loop, category: data_file, base: bag, set: [material.file=@DATA@/hostile/material_alias_loop.yaml], expect: [material.file, material_alias_loop.yaml, nested deeper than 64 levels]}
  - {id: r2_set_value_second_document, category: command_line, base: advect, set: ["time.end_s=0.05\n---\n9"], expect: ["--set 'time.end_s'", 2 YAML documents]}
  - {id: r2_set_value_self_alias, category: command_line, base: chain, set: ["stages.bin.set.mesh={a: &a {b: *a}}"], expect: ["--set 'stages.bin.set.mesh'", nested deeper than 64 levels]}
  # Names (src/core/names.hpp): class and patch names [A-Za-z0-9_][A-Za-z0-9_.+-]*, at most 64.
  - {id: r2_class_name_path, category: type, base: advect, replace: [["name: fine", "name: \"../fine\""]], expect: [classes.0.name, "A-Z a-z 0-9 _ . + -"]}
  - {id: r2_class_name_comma, category: type, base: advect, replace: [["name: coarse", "name: \"coarse,extra\""]], expect: [classes.1.name, "A-Z a-z 0-9 _ . + -"]}
  - {id: r2_class_name_newline, category: type, base: advect, replace: [["name: fine", "name: \"fi\\nne\""]], expect: [classes.0.name, "A-Z a-z 0-9 _ . + -"]}
  - {id: r2_class_name_markup, category: type, base: bin, set: ["classes.0.name=<i>fine"], expect: [classes.0.name, "A-Z a-z 0-9 _ . + -"]}
  - {id: r2_class_name_too_long, category: size, base: advect, replace: [["name: fine", "name: fxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx"]], expect: [classes.0.name, 1 to 64 characters]}
  - {id: r2_conveyor_class_label_quote, category: type, base: conveyor, set: ["classes.4.name=dust \"0.5\", mm"], expect: [classes.4.name, "< > = and space"]}
  - {id: r2_gmsh_patch_name, category: mesh_file, base: advect_gmsh, replace: [[good_block.msh, bad_patch_name.msh], ["xmin: {type: inflow", "\"x/min,<b>\": {type: inflow"]], expect: [mesh.file, "bad_patch_name.msh:9", "physical name of dimension 2, tag 1", "A-Z a-z 0-9 _ . + -"]}
  # No error quotes a file's text (reject: substrings the message must not contain).
  - {id: r2_mesh_is_passwd, category: mesh_file, base: advect_gmsh, set: [mesh.file=../../../../../../../../../etc/passwd], expect: [mesh.file, "passwd:1", does not start with $MeshFormat], reject: ["root:"]}
  - {id: r2_impact_table_cell_not_echoed, category: data_file, base: conveyor, set: [breakage.impact_table.file=@DATA@/hostile/impact_table_secret.csv], expect: [breakage.impact_table.file, "impact_table_secret.csv:3", column 7 is not a number], reject: [hunter2]}
