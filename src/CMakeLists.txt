# One core library (a folder per module) and one thin CLI.
# Every module folder under galaxy/ is part of the core library (new modules need no edit here).
file(GLOB GALAXY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/galaxy/*/*.cpp)
add_library(galaxy STATIC ${GALAXY_SOURCES})
target_include_directories(galaxy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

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
target_compile_definitions(galaxy PUBLIC
  GALAXYVDB_VERSION="${PROJECT_VERSION}"
  GALAXYVDB_OCIO_CONFIG="${PROJECT_SOURCE_DIR}/pipeline/ocio/config.ocio")
target_link_libraries(galaxy PUBLIC OpenVDB::openvdb TBB::tbb glm::glm
  PRIVATE OpenImageIO::OpenImageIO PkgConfig::OCIO PkgConfig::CFITSIO nlohmann_json::nlohmann_json
          PkgConfig::EPOXY PkgConfig::GLFW)
# The batch catalogue (galaxy/batch/) is TOML, read through toml++ (Debian: libtomlplusplus-dev).
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
target_link_libraries(galaxy PRIVATE PkgConfig::TOMLPP)

file(GLOB GALAXYVDB_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/galaxyvdb/*.cpp)
add_executable(galaxyvdb ${GALAXYVDB_TOOL_SOURCES})
target_link_libraries(galaxyvdb PRIVATE galaxy CLI11::CLI11 nlohmann_json::nlohmann_json)
# The Blender add-on folder that `galaxyvdb blender render` runs (found beside an install first).
target_compile_definitions(galaxyvdb PRIVATE GALAXYVDB_BLENDER_DIR="${PROJECT_SOURCE_DIR}/blender")
