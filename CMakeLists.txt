# galaxyvdb: 3D volumes of spiral galaxies from 2D images (Hildebrand, Magnor & Froehlich, WSCG 2006).
cmake_minimum_required(VERSION 3.25)
project(galaxyvdb VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(GALAXYVDB_BUILD_TESTS "Build the tests" ON)
option(GALAXYVDB_BUILD_BENCH "Build the benchmarks (target bench)" ON)
# OFF: the CPU tools only (a render farm or CI without EGL/GLFW): no src/galaxy/gpu, no `view`, no
# `flyby --gpu` (both a clear error), no GPU tests.
option(GALAXYVDB_WITH_GPU "Build the GLSL viewer and GPU fly-bys (needs libepoxy, EGL and GLFW)" ON)

# Dependencies, all from Debian 12 (see ../README.md). Workarounds for Debian's packaging:
# OpenVDB ships a Find module only; TBB must be found first.
find_package(TBB CONFIG REQUIRED)
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED COMPONENTS openvdb nanovdb)
# OpenImageIO's interface lists a non-existent opencv include dir: drop it.
find_package(OpenImageIO CONFIG REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
get_target_property(_oiio_inc OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
list(FILTER _oiio_inc EXCLUDE REGEX "opencv")
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_inc}")
# OpenColorIO's CMake config points at /include in Debian: use pkg-config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET OpenColorIO>=2.1)
# FITS through cfitsio (OpenImageIO 2.4's FITS reader drops a row and ignores BSCALE/BZERO/BLANK).
pkg_check_modules(CFITSIO REQUIRED IMPORTED_TARGET cfitsio)
# OpenGL 4.3+ through libepoxy (EGL for headless, GLFW for windows).
if(GALAXYVDB_WITH_GPU)
  pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
  pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
else()
  message(STATUS "GALAXYVDB_WITH_GPU=OFF: building without the GPU module (no view, no flyby --gpu)")
endif()
find_package(glm REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

add_compile_options(-Wall -Wextra -Wpedantic)

add_subdirectory(src)
if(GALAXYVDB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
