# One core library (a folder per module) and one thin CLI.
add_library(galaxy STATIC
  galaxy/core/error.cpp
  galaxy/core/atomic_file.cpp
  galaxy/model/extinction.cpp
  galaxy/model/model_params.cpp
  galaxy/model/p_table.cpp
  galaxy/vdb/volume_io.cpp
  galaxy/render/camera.cpp
  galaxy/render/raymarch.cpp
  galaxy/image/image_io.cpp
  galaxy/synth/synth.cpp
)
target_include_directories(galaxy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
target_compile_definitions(galaxy PUBLIC
  GALAXYVDB_VERSION="${PROJECT_VERSION}"
  GALAXYVDB_OCIO_CONFIG="${PROJECT_SOURCE_DIR}/pipeline/ocio/config.ocio")
target_link_libraries(galaxy PUBLIC OpenVDB::openvdb TBB::tbb glm::glm
  PRIVATE OpenImageIO::OpenImageIO PkgConfig::OCIO nlohmann_json::nlohmann_json)

add_executable(galaxyvdb
  tools/galaxyvdb/main.cpp
  tools/galaxyvdb/cmd_synth.cpp
  tools/galaxyvdb/cmd_render.cpp
  tools/galaxyvdb/cmd_info.cpp
  tools/galaxyvdb/cmd_table.cpp
)
target_link_libraries(galaxyvdb PRIVATE galaxy CLI11::CLI11 nlohmann_json::nlohmann_json)
