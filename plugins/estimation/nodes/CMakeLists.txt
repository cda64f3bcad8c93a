# The "estimation" plugin (libtopspin-estimation.so): the estimator, spin, outlier-filter and
# predictor nodes on topspin_estimation_lib. Every *.cpp of this folder is part of the plugin;
# exactly one (estimation_plugin.cpp) holds the TOPSPIN_PLUGIN block. See docs/estimation.md.
file(GLOB _estimation_node_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
topspin_add_plugin(estimation
  SOURCES ${_estimation_node_sources}
  LIBRARIES topspin_estimation_lib topspin_messages topspin_domain_params)
target_compile_options(topspin_plugin_estimation PRIVATE -Wall -Wextra)
