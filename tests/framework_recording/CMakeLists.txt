# Recording and replay: the MCAP writer and reader (format, round trips, truncation, corruption,
# SIGKILL safety, fuzz regressions) and the core/Recorder, core/Replay and core/CsvSink nodes.
topspin_add_test(framework_mcap_test
  SOURCES mcap_test.cpp mcap_compression_test.cpp mcap_sigkill_test.cpp fuzz_regressions_test.cpp
          ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_mcap_reader.cpp
  LIBRARIES topspin_core PkgConfig::TOPSPIN_ZSTD PkgConfig::TOPSPIN_LZ4
  LABELS recording)
topspin_add_test(framework_recording_nodes_test
  SOURCES recording_nodes_test.cpp
  LIBRARIES topspin_core
  LABELS recording)
add_dependencies(framework_recording_nodes_test topspin_plugin_core)
topspin_add_test(framework_mcap_cli_test
  SOURCES mcap_cli_test.cpp
  LIBRARIES topspin_core
  LABELS recording)
add_dependencies(framework_mcap_cli_test topspin)
