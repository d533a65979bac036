# Benchmarks (Google Benchmark): not registered with ctest. `make bench` builds galaxy_bench and the
# galaxyvdb tool and runs pipeline/bench.sh, which writes its results under <build>/bench/.
find_package(benchmark REQUIRED)

add_executable(galaxy_bench render_bench.cpp)
target_link_libraries(galaxy_bench PRIVATE galaxy benchmark::benchmark)

add_custom_target(bench
  COMMAND bash ${PROJECT_SOURCE_DIR}/pipeline/bench.sh ${PROJECT_BINARY_DIR}
  WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
  COMMENT "Running the benchmarks (pipeline/bench.sh)"
  USES_TERMINAL
  VERBATIM)
add_dependencies(bench galaxy_bench galaxyvdb)
