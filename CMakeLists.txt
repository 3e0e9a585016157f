cmake_minimum_required(VERSION 3.25)
project(seedsim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SEEDSIM_WERROR "Treat warnings in seedsim's own code as errors" OFF)
option(SEEDSIM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SEEDSIM_BUILD_TESTS "Build the test suite" ON)
# Developer aid: sub-directories of src/ and tests/ to leave out (e.g. "calibration;shapes").
set(SEEDSIM_SKIP "" CACHE STRING "src/ and tests/ sub-directories to skip")

# ---- Dependencies: Debian packages only ------------------------------------------------------
# Bullet: the double-precision build. find_package reads BulletConfig-float64.cmake, then the
# precision probe below proves that headers and libraries agree.
find_package(Bullet REQUIRED CONFIGS BulletConfig-float64.cmake)
set(SEEDSIM_BULLET_INCLUDE_DIR "${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR}")
set(SEEDSIM_BULLET_LIBS "")
foreach(_lib LinearMath-float64 BulletCollision-float64 BulletDynamics-float64)
  find_library(_path_${_lib} NAMES ${_lib} PATHS "${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS}" REQUIRED)
  list(APPEND SEEDSIM_BULLET_LIBS "${_path_${_lib}}")
endforeach()
# BulletDynamics depends on BulletCollision depends on LinearMath: link order matters.
list(REVERSE SEEDSIM_BULLET_LIBS)
include(cmake/CheckBulletPrecision.cmake)
add_library(seedsim_bullet INTERFACE)
target_include_directories(seedsim_bullet SYSTEM INTERFACE "${SEEDSIM_BULLET_INCLUDE_DIR}")
target_compile_definitions(seedsim_bullet INTERFACE BT_USE_DOUBLE_PRECISION)
target_link_libraries(seedsim_bullet INTERFACE ${SEEDSIM_BULLET_LIBS})

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(assimp REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Boost REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(NLopt REQUIRED)
find_package(Threads REQUIRED)

add_library(seedsim_hdf5 INTERFACE)
target_include_directories(seedsim_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(seedsim_hdf5 INTERFACE ${HDF5_LIBRARIES})
target_compile_definitions(seedsim_hdf5 INTERFACE ${HDF5_DEFINITIONS})

# ---- Options applied to seedsim's own targets only ---------------------------------------------
add_library(seedsim_options INTERFACE)
target_compile_options(seedsim_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wnull-dereference
  -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
if(SEEDSIM_WERROR)
  target_compile_options(seedsim_options INTERFACE -Werror)
endif()
if(SEEDSIM_SANITIZE)
  target_compile_options(seedsim_options INTERFACE -fsanitize=address,undefined
    -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(seedsim_options INTERFACE -fsanitize=address,undefined)
endif()
target_compile_definitions(seedsim_options INTERFACE
  SEEDSIM_VERSION="${PROJECT_VERSION}" SEEDSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_subdirectory(callbacks)
if(NOT "shapes" IN_LIST SEEDSIM_SKIP)
  add_subdirectory(shapes)
endif()
add_subdirectory(src)
add_subdirectory(scenarios)
if(SEEDSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
