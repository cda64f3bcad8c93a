# Fuzz target of the eval area: the CSV reader of recorded flights (plugins/eval/lib), built in
# the clang fuzz configuration with the library sources compiled into the fuzzer.
set(_eval_lib ${PROJECT_SOURCE_DIR}/plugins/eval/lib)
topspin_add_fuzzer(fuzz_csv_flight
  SOURCES ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_csv_flight.cpp
          ${PROJECT_SOURCE_DIR}/plugins/domain/src/csv_table.cpp
          ${_eval_lib}/src/csv_flight_reader.cpp
  INCLUDES ${_eval_lib}/include ${PROJECT_SOURCE_DIR}/plugins/domain/include
  LIBRARIES Eigen3::Eigen)
