# libFuzzer targets for every reader of user input (issue 8). A project of its own, built with
# clang only (.ci/run: cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++): each
# target compiles the reader's sources directly with -fsanitize=fuzzer,address,undefined, so
# the fuzz build needs neither Bullet nor HDF5 and takes about a minute on two cores.
#
#   fuzz_config  scenarios/common/config.cpp: layered TOML, --set overrides, typed getters
#   fuzz_clump   shapes/clump_file.cpp: clump files
#   fuzz_mesh    shapes/mesh_io.cpp + mesh.cpp: OBJ, STL and PLY through assimp, weld, repair
#   fuzz_design  src/calibration/design_csv.cpp: design CSV files
#   fuzz_recording  src/diagnosis/recording_set.cpp: recording CSVs and experiment.toml
#   fuzz_pile    scenarios/repose/pile_csv.cpp: saved piles (repose --pile)
#   fuzz_rig     scenarios/rig/rig.cpp: the single-contact rig's TOML file
#
# Run one: build-fuzz/fuzz_clump -runs=20000 <new-dir> tests/fuzz/corpus/clump
# (libFuzzer adds what it finds to the FIRST directory: give an empty one to keep the checked-in
# corpus as it is). A crash is written to ./crash-<sha1>; add it to corpus/<target>/ and fix.
cmake_minimum_required(VERSION 3.25)
project(seedsim_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

get_filename_component(SEEDSIM_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(assimp REQUIRED)

add_library(fuzz_options INTERFACE)
target_compile_options(fuzz_options INTERFACE -fsanitize=fuzzer,address,undefined
  -fno-sanitize-recover=undefined -fno-omit-frame-pointer -Wall -Wextra)
target_link_options(fuzz_options INTERFACE -fsanitize=fuzzer,address,undefined)
target_include_directories(fuzz_options INTERFACE ${SEEDSIM_ROOT} ${SEEDSIM_ROOT}/src
  ${SEEDSIM_ROOT}/scenarios/common)
target_compile_definitions(fuzz_options INTERFACE SEEDSIM_SOURCE_DIR="${SEEDSIM_ROOT}"
  SEEDSIM_VERSION="fuzz")

function(seedsim_fuzz name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp ${F_SOURCES})
  target_link_libraries(${name} PRIVATE fuzz_options ${F_LIBS})
endfunction()

seedsim_fuzz(fuzz_config SOURCES ${SEEDSIM_ROOT}/scenarios/common/config.cpp
  ${SEEDSIM_ROOT}/src/io/csv.cpp LIBS tomlplusplus::tomlplusplus)
seedsim_fuzz(fuzz_clump SOURCES ${SEEDSIM_ROOT}/shapes/clump_file.cpp
  LIBS tomlplusplus::tomlplusplus Eigen3::Eigen)
seedsim_fuzz(fuzz_mesh SOURCES ${SEEDSIM_ROOT}/shapes/mesh_io.cpp ${SEEDSIM_ROOT}/shapes/mesh.cpp
  LIBS assimp::assimp Eigen3::Eigen)
seedsim_fuzz(fuzz_design SOURCES ${SEEDSIM_ROOT}/src/calibration/design_csv.cpp
  ${SEEDSIM_ROOT}/src/calibration/design.cpp LIBS Eigen3::Eigen)
seedsim_fuzz(fuzz_recording SOURCES ${SEEDSIM_ROOT}/src/diagnosis/recording_set.cpp
  ${SEEDSIM_ROOT}/src/io/csv.cpp LIBS tomlplusplus::tomlplusplus)
seedsim_fuzz(fuzz_pile SOURCES ${SEEDSIM_ROOT}/scenarios/repose/pile_csv.cpp
  ${SEEDSIM_ROOT}/src/io/csv.cpp LIBS Eigen3::Eigen)
target_include_directories(fuzz_pile PRIVATE ${SEEDSIM_ROOT}/scenarios/repose)
file(GLOB SEEDSIM_LAW_SOURCES ${SEEDSIM_ROOT}/callbacks/laws/*.cpp)
seedsim_fuzz(fuzz_rig SOURCES ${SEEDSIM_ROOT}/scenarios/rig/rig.cpp ${SEEDSIM_LAW_SOURCES}
  LIBS tomlplusplus::tomlplusplus Eigen3::Eigen)
target_include_directories(fuzz_rig PRIVATE ${SEEDSIM_ROOT}/scenarios/rig
  ${SEEDSIM_ROOT}/callbacks)
