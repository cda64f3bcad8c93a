# libFuzzer target for the MCAP reader (framework recording, docs/recording.md). The reader's
# sources are compiled straight into the fuzzer. Seed corpus: corpus/fuzz_mcap_reader/ (complete,
# truncated, damaged and hand-made files); crashes become files in regressions/fuzz_mcap_reader/,
# which framework_mcap_test (FuzzMcapReader.*) replays in the normal build.
#   build-fuzz/fuzz/fuzz_mcap_reader -max_total_time=60 tests/fuzz/corpus/fuzz_mcap_reader
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOPSPIN_ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(TOPSPIN_LZ4 REQUIRED IMPORTED_TARGET liblz4)
topspin_add_fuzzer(fuzz_mcap_reader
  SOURCES ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_mcap_reader.cpp
          ${PROJECT_SOURCE_DIR}/framework/src/mcap_reader.cpp
          ${PROJECT_SOURCE_DIR}/framework/src/mcap_common.cpp
          ${PROJECT_SOURCE_DIR}/framework/src/message.cpp
          ${PROJECT_SOURCE_DIR}/framework/src/reflect.cpp
          ${PROJECT_SOURCE_DIR}/framework/src/time.cpp
  INCLUDES ${PROJECT_SOURCE_DIR}/framework/include
  LIBRARIES Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt PkgConfig::TOPSPIN_ZSTD PkgConfig::TOPSPIN_LZ4)
