# Installs taco's C++ API: libtaco.a (the Rust staticlib built by cargo, src/capi.rs), the
# headers, a relocatable CMake package (taco::taco) and taco.pc. Run through
# `bash cpp/install.sh PREFIX`, which builds the library first and passes its folder.
cmake_minimum_required(VERSION 3.16)
project(taco VERSION ${TACO_VERSION} LANGUAGES CXX)
include(CMakePackageConfigHelpers)

if(NOT DEFINED TACO_CARGO_TARGET_DIR)
  message(FATAL_ERROR "set TACO_CARGO_TARGET_DIR to cargo's (absolute) target folder; cpp/install.sh does")
endif()
set(TACO_LIB "${TACO_CARGO_TARGET_DIR}/release/libtaco.a")
# cxx-build links the generated headers under target/cxxbridge/ (symlinks into OUT_DIR).
get_filename_component(TACO_BRIDGE_H "${TACO_CARGO_TARGET_DIR}/cxxbridge/taco/src/capi.rs.h" REALPATH)
get_filename_component(TACO_CXX_H "${TACO_CARGO_TARGET_DIR}/cxxbridge/rust/cxx.h" REALPATH)
foreach(f "${TACO_LIB}" "${TACO_BRIDGE_H}" "${TACO_CXX_H}")
  if(NOT EXISTS "${f}")
    message(FATAL_ERROR "${f} is missing: build the library first (cargo build --release --lib)")
  endif()
endforeach()

# System libraries libtaco.a needs (`cargo rustc --release --lib --crate-type staticlib --
# --print native-static-libs`, minus what g++ adds itself): OpenMesh, FLANN's lz4, CGAL's
# gmp and mpfr, CHOLMOD; pthread, dl, m, rt and util for glibc < 2.34.
set(TACO_SYSTEM_LIBS OpenMeshCore lz4 gmp mpfr cholmod)
list(TRANSFORM TACO_SYSTEM_LIBS PREPEND "-l" OUTPUT_VARIABLE TACO_PC_LIBS)
string(JOIN " " TACO_PC_LIBS ${TACO_PC_LIBS} -lpthread -ldl -lm -lrt -lutil)

install(FILES "${TACO_LIB}" DESTINATION lib)
install(FILES taco/taco.h taco/progress.h taco/eigen.h DESTINATION include/taco)
install(FILES "${TACO_BRIDGE_H}" DESTINATION include/taco RENAME bridge.h)
install(FILES "${TACO_CXX_H}" DESTINATION include/rust)

set(INSTALL_LIBDIR lib)
set(INSTALL_INCLUDEDIR include)
configure_package_config_file(tacoConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/tacoConfig.cmake"
  INSTALL_DESTINATION lib/cmake/taco PATH_VARS INSTALL_LIBDIR INSTALL_INCLUDEDIR)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/tacoConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/tacoConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/tacoConfigVersion.cmake"
  DESTINATION lib/cmake/taco)
configure_file(taco.pc.in "${CMAKE_CURRENT_BINARY_DIR}/taco.pc" @ONLY)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/taco.pc" DESTINATION lib/pkgconfig)
