# Plugin "vision": the Embree renderer (render/), ball detectors, triangulation and calibration
# (lib/), and the nodes (nodes/).
foreach(_sub render lib logo logo_cnn nodes)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_sub}/CMakeLists.txt)
    add_subdirectory(${_sub})
  endif()
endforeach()
