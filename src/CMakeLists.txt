# One core library (a folder per module) and one thin CLI.
# Every module folder under galaxy/ is part of the core library (new modules need no edit here).
file(GLOB GALAXY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/galaxy/*/*.cpp)
add_library(galaxy STATIC ${GALAXY_SOURCES})
target_include_directories(galaxy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
target_compile_definitions(galaxy PUBLIC
  GALAXYVDB_VERSION="${PROJECT_VERSION}"
  GALAXYVDB_OCIO_CONFIG="${PROJECT_SOURCE_DIR}/pipeline/ocio/config.ocio")
target_link_libraries(galaxy PUBLIC OpenVDB::openvdb TBB::tbb glm::glm
  PRIVATE OpenImageIO::OpenImageIO PkgConfig::OCIO PkgConfig::CFITSIO nlohmann_json::nlohmann_json)

file(GLOB GALAXYVDB_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/galaxyvdb/*.cpp)
add_executable(galaxyvdb ${GALAXYVDB_TOOL_SOURCES})
target_link_libraries(galaxyvdb PRIVATE galaxy CLI11::CLI11 nlohmann_json::nlohmann_json)
