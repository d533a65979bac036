# The core library in three layers (a folder per module) and one thin CLI:
#   galaxy_base        core/ and image/: errors, files, processes, the image type, pictures in and out, colour;
#   galaxy_preprocess  preprocess/: sky, stars, segmentation, geometry, de-projection, on galaxy_base only (no VDB,
#                      no renderer, no recon: `galaxy_preprocess_check` below links it alone, so a use of anything
#                      else fails to link);
#   galaxy             every other module folder (new modules need no edit here).
file(GLOB GALAXY_BASE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/galaxy/core/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/galaxy/image/*.cpp)
file(GLOB GALAXY_PREPROCESS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/galaxy/preprocess/*.cpp)
file(GLOB GALAXY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/galaxy/*/*.cpp)
list(FILTER GALAXY_SOURCES EXCLUDE REGEX "/galaxy/(core|image|preprocess)/")
if(NOT GALAXYVDB_WITH_GPU)
  list(FILTER GALAXY_SOURCES EXCLUDE REGEX "/galaxy/gpu/") # and with it every use of EGL, GLFW, epoxy
endif()
add_library(galaxy_base STATIC ${GALAXY_BASE_SOURCES})
target_include_directories(galaxy_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
target_compile_definitions(galaxy_base PUBLIC GALAXYVDB_VERSION="${PROJECT_VERSION}")
target_link_libraries(galaxy_base PUBLIC TBB::tbb glm::glm
  PRIVATE OpenEXR::OpenEXR PkgConfig::OCIO PkgConfig::CFITSIO nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
add_library(galaxy_preprocess STATIC ${GALAXY_PREPROCESS_SOURCES})
target_link_libraries(galaxy_preprocess PUBLIC galaxy_base)
# The boundary, held at link time: the pre-processing chain and nothing but galaxy_base.
add_executable(galaxy_preprocess_check ${CMAKE_CURRENT_SOURCE_DIR}/tools/preprocess_check/main.cpp)
target_link_libraries(galaxy_preprocess_check PRIVATE galaxy_preprocess)

add_library(galaxy STATIC ${GALAXY_SOURCES})
target_include_directories(galaxy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(galaxy PUBLIC galaxy_preprocess galaxy_base)

# GLSL sources embedded in the library (src/galaxy/gpu), plus the assembled shader for validation.
file(GLOB GALAXY_SHADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*)
set(PNANOVDB_HEADER /usr/include/nanovdb/PNanoVDB.h)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/galaxy/gpu/shader_text.h ${PROJECT_BINARY_DIR}/shaders/march_assembled.frag
  COMMAND ${CMAKE_COMMAND} -DSHADER_DIR=${PROJECT_SOURCE_DIR}/shaders -DPNANOVDB=${PNANOVDB_HEADER}
          -DOUT_HEADER=${CMAKE_CURRENT_BINARY_DIR}/generated/galaxy/gpu/shader_text.h
          -DOUT_ASSEMBLED=${PROJECT_BINARY_DIR}/shaders/march_assembled.frag
          -P ${PROJECT_SOURCE_DIR}/shaders/embed.cmake
  DEPENDS ${GALAXY_SHADERS} ${PNANOVDB_HEADER}
  COMMENT "Embedding GLSL sources")
add_custom_target(galaxy_shaders DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/generated/galaxy/gpu/shader_text.h)
add_dependencies(galaxy galaxy_shaders)
target_link_libraries(galaxy PUBLIC OpenVDB::openvdb TBB::tbb glm::glm
  PRIVATE OpenEXR::OpenEXR PkgConfig::OCIO PkgConfig::CFITSIO nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})

# OpenImageIO as a module the library opens when a command first needs it (galaxy/image/oiio_module.h: its ~260
# shared libraries took half of a whole `galaxyvdb render`). Built into <build>/lib/galaxyvdb and installed into
# <prefix>/lib/galaxyvdb, where the library looks for it relative to the executable.
add_library(galaxyvdb_oiio MODULE ${CMAKE_CURRENT_SOURCE_DIR}/plugins/oiio/oiio_module.cpp)
target_include_directories(galaxyvdb_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(galaxyvdb_oiio PRIVATE OpenImageIO::OpenImageIO)
set_target_properties(galaxyvdb_oiio PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/galaxyvdb)
add_dependencies(galaxy_base galaxyvdb_oiio)
install(TARGETS galaxyvdb_oiio LIBRARY DESTINATION lib/galaxyvdb)
if(GALAXYVDB_WITH_GPU)
  target_link_libraries(galaxy PRIVATE PkgConfig::EPOXY PkgConfig::GLFW)
endif()
# The batch catalogue (galaxy/batch/) is TOML, read through toml++ (Debian: libtomlplusplus-dev).
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
target_link_libraries(galaxy PRIVATE PkgConfig::TOMLPP)

file(GLOB GALAXYVDB_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/galaxyvdb/*.cpp)
add_executable(galaxyvdb ${GALAXYVDB_TOOL_SOURCES})
target_link_libraries(galaxyvdb PRIVATE galaxy CLI11::CLI11 nlohmann_json::nlohmann_json)
# 1: `view` and `flyby --gpu` (galaxy/gpu); 0: both are a clear error.
target_compile_definitions(galaxyvdb PRIVATE GALAXYVDB_WITH_GPU=$<BOOL:${GALAXYVDB_WITH_GPU}>)

# Data the binary finds beside itself, at <bin>/../share/galaxyvdb (galaxy/core/data_dir.h): the
# OpenColorIO config, the Blender add-on, the GLSL sources (also embedded, for reference). Copied into
# the build tree's share/galaxyvdb (build/src/galaxyvdb finds build/share/galaxyvdb) and installed by
# `cmake --install` into <prefix>/bin and <prefix>/share/galaxyvdb, the same layout.
set(GALAXYVDB_DATA_FILES pipeline/ocio/config.ocio)
file(GLOB _luts RELATIVE ${PROJECT_SOURCE_DIR} CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/pipeline/ocio/luts/*)
file(GLOB_RECURSE _blender RELATIVE ${PROJECT_SOURCE_DIR} CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/blender/*)
list(FILTER _blender EXCLUDE REGEX "__pycache__|\\.pyc$")
file(GLOB _shaders RELATIVE ${PROJECT_SOURCE_DIR} CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*)
list(FILTER _shaders EXCLUDE REGEX "\\.cmake$")
foreach(f ${GALAXYVDB_DATA_FILES} ${_luts} ${_blender} ${_shaders})
  string(REGEX REPLACE "^pipeline/" "" dest ${f})
  configure_file(${PROJECT_SOURCE_DIR}/${f} ${PROJECT_BINARY_DIR}/share/galaxyvdb/${dest} COPYONLY)
  get_filename_component(dest_dir ${dest} DIRECTORY)
  install(FILES ${PROJECT_SOURCE_DIR}/${f} DESTINATION share/galaxyvdb/${dest_dir})
endforeach()
install(TARGETS galaxyvdb RUNTIME DESTINATION bin)
