# Vision geometry: camera model and calibration files (topspin_domain), triangulation,
# calibration, footage source (topspin_vision_geometry_lib).
topspin_add_test(vision_camera_model_test
  SOURCES camera_model_test.cpp
  LIBRARIES topspin_domain
  LABELS vision_geometry)
topspin_add_test(vision_triangulation_test
  SOURCES triangulation_test.cpp
  LIBRARIES topspin_vision_geometry_lib
  LABELS vision_geometry)
topspin_add_test(vision_calibration_board_test
  SOURCES calibration_board_test.cpp
  LIBRARIES topspin_vision_geometry_lib
  LABELS vision_geometry)
topspin_add_test(vision_calibration_test
  SOURCES calibration_test.cpp
  LIBRARIES topspin_vision_geometry_lib
  LABELS vision_geometry)
topspin_add_test(vision_calibration_command_test
  SOURCES calibration_command_test.cpp
  LIBRARIES topspin_vision_geometry_lib
  LABELS vision_geometry)
topspin_add_test(vision_footage_source_test
  SOURCES footage_source_test.cpp
  LIBRARIES topspin_vision_geometry_lib
  LABELS vision_geometry)
topspin_add_test(vision_triangulation_evaluation_test
  SOURCES triangulation_evaluation_test.cpp
  LIBRARIES topspin_vision_geometry_lib
  LABELS vision_geometry)
topspin_add_test(vision_fuzz_regressions_test
  SOURCES fuzz_regressions_test.cpp vision_geometry_fuzz_entry.cpp
  LIBRARIES topspin_vision_geometry_lib
  LABELS vision_geometry)
# Real photographs (OpenCV's stereo sample pairs from Debian's opencv-doc) and rendered ChArUco
# views; the board spec parser.
topspin_add_test(vision_calibration_target_test
  SOURCES calibration_target_test.cpp
  LIBRARIES topspin_vision_geometry_lib opencv_calib3d opencv_aruco
  LABELS vision_geometry)
topspin_add_test(vision_calibration_real_test
  SOURCES calibration_real_test.cpp
  LIBRARIES topspin_vision_geometry_lib
  LABELS vision_geometry)
