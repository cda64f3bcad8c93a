# Fuzz targets of the simulated world (plugins/sim/lib): the DeepMind ball-state JSON reader
# and the world fed with hostile launch and racket states. The library sources are compiled
# straight into the fuzzers (no gcc-built library is linked).
set(_sim_dir ${PROJECT_SOURCE_DIR}/plugins/sim/lib)
set(_sim_includes ${_sim_dir}/include ${PROJECT_SOURCE_DIR}/plugins/domain/include)

topspin_add_fuzzer(fuzz_sim_ball_states
  SOURCES ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_sim_ball_states.cpp
          ${_sim_dir}/src/dataset_launcher.cpp
          ${_sim_dir}/src/events.cpp
  INCLUDES ${_sim_includes}
  LIBRARIES Eigen3::Eigen nlohmann_json::nlohmann_json)

topspin_add_fuzzer(fuzz_sim_world
  SOURCES ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_sim_world.cpp
          ${_sim_dir}/src/truth_physics.cpp
          ${_sim_dir}/src/contact.cpp
          ${PROJECT_SOURCE_DIR}/plugins/domain/src/surface_contact.cpp
          ${_sim_dir}/src/racket.cpp
          ${_sim_dir}/src/scene.cpp
          ${_sim_dir}/src/events.cpp
          ${_sim_dir}/src/world.cpp
          ${_sim_dir}/src/referee.cpp
          ${_sim_dir}/src/observation_model.cpp
          ${PROJECT_SOURCE_DIR}/plugins/domain/src/table.cpp
  INCLUDES ${_sim_includes}
  LIBRARIES Eigen3::Eigen)
