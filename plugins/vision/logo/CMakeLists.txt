# topspin_logo_lib: the ball's logo seen by the spin camera (plain C++, no framework): the ball
# cropper (background difference + a virtual camera looking straight at the ball), the image
# processing logo method (Appendix B II-B to II-D). See docs/spin.md.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
file(GLOB _logo_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(topspin_logo_lib STATIC ${_logo_sources})
add_library(topspin::logo_lib ALIAS topspin_logo_lib)
set_target_properties(topspin_logo_lib PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(topspin_logo_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(topspin_logo_lib PUBLIC topspin_domain opencv_core opencv_imgproc Eigen3::Eigen)
target_compile_options(topspin_logo_lib PUBLIC
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wno-deprecated-enum-enum-conversion>)
target_compile_options(topspin_logo_lib PRIVATE -Wall -Wextra)

# topspin_logo_dataset_lib: rendered spin-camera crops with exact truth (training set of the CNN,
# ground truth of the tests and benchmarks). Needs the Embree renderer.
if(TARGET topspin_render_lib)
  file(GLOB _logo_dataset_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dataset/src/*.cpp)
  add_library(topspin_logo_dataset_lib STATIC ${_logo_dataset_sources})
  add_library(topspin::logo_dataset_lib ALIAS topspin_logo_dataset_lib)
  set_target_properties(topspin_logo_dataset_lib PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_include_directories(topspin_logo_dataset_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/dataset/include)
  target_link_libraries(topspin_logo_dataset_lib PUBLIC topspin_logo_lib topspin_render_lib)
  target_compile_options(topspin_logo_dataset_lib PRIVATE -Wall -Wextra)
endif()
