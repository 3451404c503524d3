cmake_minimum_required(VERSION 3.18)
project(taco_cpp LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# Debian 12 packages: libopenmesh-dev, libcgal-dev, libflann-dev, libeigen3-dev,
# libspectra-dev, libsuitesparse-dev.
# CGAL ships its own FindOpenMesh.cmake: ask for OpenMesh's own config explicitly.
find_package(OpenMesh CONFIG REQUIRED)
find_package(CGAL CONFIG REQUIRED)
find_package(flann CONFIG REQUIRED)
find_package(Eigen3 CONFIG REQUIRED)

# FLANN's C++ API is header-only here; linking flann::flann_cpp would whole-archive
# the static library, so take only its include directories.
get_target_property(FLANN_INCLUDES flann::flann_cpp INTERFACE_INCLUDE_DIRECTORIES)

# Heavy translation units, one library each, behind the firewall header include/taco/plain.h.
add_library(taco_cpp STATIC
  src/flann_nn.cpp
  src/flann_nd.cpp
  src/cgal_surface.cpp
  src/cgal_aabb.cpp
  src/cgal_geodesics.cpp
  src/om_ls3.cpp
  src/om_qecd.cpp
  src/spectra_eigs.cpp
  src/cholmod_solver.cpp)
# Spectra is header-only (libspectra-dev); CHOLMOD's headers are in suitesparse/.
target_include_directories(taco_cpp PRIVATE include ${FLANN_INCLUDES} /usr/include/suitesparse)
target_link_libraries(taco_cpp PRIVATE CGAL::CGAL OpenMeshCore Eigen3::Eigen)
target_compile_definitions(taco_cpp PRIVATE _USE_MATH_DEFINES)
# The eigensolver's dense re-orthogonalisation runs twice as fast with the host's vector
# units (michael0: 9.7 s -> 5.1 s). Only this file: the remeshing files must keep
# MeshLab's exact arithmetic. TACO_PORTABLE=1 (environment of `cargo build`) turns it off.
option(TACO_NATIVE "build the eigensolver for the host CPU" ON)
# That file renames Eigen's namespace, so its Eigen code never merges with the other
# files' or a C++ consumer's (see its header comment).
if(TACO_NATIVE)
  set_source_files_properties(src/spectra_eigs.cpp PROPERTIES COMPILE_OPTIONS "-march=native")
endif()

install(TARGETS taco_cpp ARCHIVE DESTINATION lib)
