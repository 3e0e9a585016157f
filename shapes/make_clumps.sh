#!/bin/sh
# Regenerates the shipped meshes and clumps in meshes/ (run from the repository root after
# building: cmake --build build --target make_meshes clump).
#   shapes/make_clumps.sh [build-dir]
set -e
build=${1:-build}
"$build/shapes/make_meshes" -o meshes
for seed in horse_tooth truncated_pyramid ellipsoid_cone spheroid; do
  "$build/shapes/clump" "meshes/$seed.stl" --unit mm --mass 0.31 -n 20
done
# Soil particles: quartz-like particle density 2650 kg/m^3 (see shapes/README.md).
"$build/shapes/clump" meshes/soil_sphere.stl --unit mm --density 2650 -n 1
"$build/shapes/clump" meshes/soil_cylinder.stl --unit mm --density 2650 -n 10
"$build/shapes/clump" meshes/soil_tetrahedron.stl --unit mm --density 2650 -n 10
