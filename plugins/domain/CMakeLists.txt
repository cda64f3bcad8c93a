# libtopspin_domain: the table tennis knowledge every plugin shares (ball physics, table and net
# geometry, camera model, robot kinematics). Plain C++ on Eigen; no framework dependency, so it
# can be tested and benchmarked on its own.
file(GLOB _domain_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(topspin_domain SHARED ${_domain_sources})
add_library(topspin::domain ALIAS topspin_domain)
set_target_properties(topspin_domain PROPERTIES EXPORT_NAME domain)
target_include_directories(topspin_domain PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(topspin_domain PUBLIC Eigen3::Eigen)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/extra.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/extra.cmake)
endif()
install(TARGETS topspin_domain EXPORT topspinTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# topspin_domain_params: parameter groups of the domain's concepts for nodes (header-only; the
# one part of the domain that knows the framework's NodeSpec). A node declares a group through
# its add_*_params() function and reads it with *_from_params(), so every node that models the
# same thing reads the same names, units and defaults.
add_library(topspin_domain_params INTERFACE)
add_library(topspin::domain_params ALIAS topspin_domain_params)
target_include_directories(topspin_domain_params INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/node_params/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(topspin_domain_params INTERFACE topspin_domain topspin_core)
install(DIRECTORY node_params/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
