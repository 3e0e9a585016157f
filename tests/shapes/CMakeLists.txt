# Shapes (issue 3). unit: mass properties, mesh reading and validation, clump file, the N = 1
# sphere case (milliseconds to a few seconds, also run under ASan). physics: clump fitting on the
# shipped seed meshes (convergence in N, the horse-tooth target, method comparison): seconds.
seedsim_add_test(shapes_mass_properties LABEL unit SOURCES test_mass_properties.cpp
  LIBS seedsim_shapes)
seedsim_add_test(shapes_mesh_io LABEL unit SOURCES test_mesh_io.cpp LIBS seedsim_shapes)
seedsim_add_test(shapes_clump_file LABEL unit SOURCES test_clump_file.cpp LIBS seedsim_shapes)
seedsim_add_test(shapes_clump_unit LABEL unit SOURCES test_clump_unit.cpp LIBS seedsim_shapes)
seedsim_add_test(shapes_clump_fidelity LABEL physics SOURCES test_clump_fidelity.cpp
  LIBS seedsim_shapes)
