# Graph files: parsing, merging, overriding and validating (framework/src/graph_*.cpp).
# The fuzzer's entry point is compiled in too, to replay its seed corpus and regressions.
file(GLOB _graph_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
topspin_add_test(framework_graph_test
  SOURCES ${_graph_test_sources} ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_graph_loader.cpp
  LIBRARIES topspin_core
  LABELS framework)
target_include_directories(framework_graph_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# The 200-node graph load time, as a Google Benchmark (benchmarks/ belongs to no
# graph-owned folder, so it is defined here; its executable lands in the build's benchmarks/).
if(TOPSPIN_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  topspin_add_benchmark(framework_graph_bench SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/graph_bench.cpp LIBRARIES topspin_core)
  target_include_directories(framework_graph_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()
