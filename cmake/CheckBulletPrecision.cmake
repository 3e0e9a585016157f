# Bullet's headers change the layout of every class with BT_USE_DOUBLE_PRECISION. A program
# compiled with one precision and linked against a library built with the other corrupts memory
# silently, so configure refuses to go on unless both agree. Two checks:
#  1. link: btScalar appears in mangled symbol names, so calling a library function that takes a
#     btScalar fails to link when the precisions differ;
#  2. run: a sphere's AABB computed inside the library must match the expected numbers.
set(_probe_dir "${CMAKE_BINARY_DIR}/bullet_precision_probe")
file(MAKE_DIRECTORY "${_probe_dir}")
file(WRITE "${_probe_dir}/probe.cpp" [=[
#include <btBulletCollisionCommon.h>
#include <cstdio>
int main() {
#ifndef BT_USE_DOUBLE_PRECISION
  std::puts("seedsim is built with BT_USE_DOUBLE_PRECISION undefined");
  return 2;
#else
  static_assert(sizeof(btScalar) == sizeof(double), "btScalar is not double");
  btSphereShape sphere(btScalar(0.25));
  btVector3 inertia;
  sphere.calculateLocalInertia(btScalar(2.0), inertia);  // library code, takes btScalar
  btTransform t;
  t.setIdentity();
  t.setOrigin(btVector3(1.0, 2.0, 3.0));
  btVector3 lo, hi;
  sphere.getAabb(t, lo, hi);
  const bool ok = lo.x() == 0.75 && hi.z() == 3.25 && inertia.x() == btScalar(0.4 * 2.0 * 0.0625);
  std::printf("%s\n", ok ? "double" : "mismatch");
  return ok ? 0 : 1;
#endif
}
]=])
try_run(_bt_run_result _bt_compile_result
  "${_probe_dir}/build" "${_probe_dir}/probe.cpp"
  CMAKE_FLAGS "-DINCLUDE_DIRECTORIES=${SEEDSIM_BULLET_INCLUDE_DIR}"
  COMPILE_DEFINITIONS ${BULLET_DEFINITIONS}
  LINK_LIBRARIES ${SEEDSIM_BULLET_LIBS}
  COMPILE_OUTPUT_VARIABLE _bt_compile_out
  RUN_OUTPUT_VARIABLE _bt_run_out)
if(NOT _bt_compile_result)
  message(FATAL_ERROR
    "Bullet precision check: a double-precision probe does not link against "
    "${SEEDSIM_BULLET_LIBS}. The Bullet libraries found are not the double-precision "
    "(*-float64) build, or BT_USE_DOUBLE_PRECISION is not defined. Install libbullet-dev and "
    "use BulletConfig-float64.\n${_bt_compile_out}")
endif()
if(NOT _bt_run_result EQUAL 0)
  message(FATAL_ERROR
    "Bullet precision check: library and headers disagree on btScalar "
    "(probe said '${_bt_run_out}'). Refusing to build: mixed precision corrupts memory.")
endif()
message(STATUS "Bullet precision check: headers and ${SEEDSIM_BULLET_LIBS} are both double")
