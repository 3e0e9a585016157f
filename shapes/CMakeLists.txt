# Shapes (issue 3): meshes in, multi-sphere clumps out. See shapes/README.md.
add_library(seedsim_shapes STATIC
  clump_file.cpp
  clump_fit.cpp
  mass_properties.cpp
  mesh.cpp
  mesh_io.cpp
  mesh_query.cpp
  parametric.cpp
  render.cpp
  sha256.cpp)
target_include_directories(seedsim_shapes PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(seedsim_shapes
  PUBLIC seedsim_common Eigen3::Eigen
  PRIVATE seedsim_options assimp::assimp tomlplusplus::tomlplusplus PkgConfig::CAIRO)
# GCC 12 reports a false -Wrestrict inside std::string operator+ as inlined into
# seedsim::InputError::format (GCC bug 105329, fixed in GCC 13); only the warning is silenced.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(seedsim_shapes PUBLIC -Wno-restrict)
endif()

add_executable(clump clump_main.cpp)
target_link_libraries(clump PRIVATE seedsim_shapes seedsim_options CLI11::CLI11)

add_executable(make_meshes make_meshes_main.cpp)
target_link_libraries(make_meshes PRIVATE seedsim_shapes seedsim_options CLI11::CLI11)
