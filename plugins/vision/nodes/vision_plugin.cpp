// The "vision" plugin (libtopspin-vision.so): ball detectors, triangulation, detection and
// footage sources as framework nodes, and the `topspin calibrate` command (docs/vision-nodes.md).
//
// Each node registers itself in its own file with TOPSPIN_REGISTER_NODE:
//   vision/DetectorUpdated, vision/Detector2018   detector_nodes.cpp
//   vision/Triangulation                          triangulation_node.cpp
//   vision/PixelDetectionsCsv                     pixel_detections_csv_node.cpp
//   vision/Footage                                footage_node.cpp
//   vision/FrameWriter                            frame_writer_node.cpp
//   vision/BallCropper                            ball_cropper_node.cpp   the spin camera's crops
//   vision/LogoDetector                           logo_detector_node.cpp  logo by image processing
//   vision/CropWriter, vision/CropFolderSource    crop_writer_node.cpp, crop_folder_source_node.cpp
//   vision/LogoCnn                                logo_cnn_node.cpp (with libtorch only)
// The rendered cameras (sim/Camera, sim/PixelCamera) are nodes of the sim plugin, next to the
// ball world they render. This file holds the plugin's one TOPSPIN_PLUGIN block.
#include <topspin/plugin.h>

#include "topspin/vision/calibration_command.h"
#ifdef TOPSPIN_HAVE_SPIN_TRAIN
#include "topspin/logo_cnn/spin_commands.h"
#endif

TOPSPIN_PLUGIN("vision", TOPSPIN_VERSION_STRING) {
  registry.add_command("calibrate",
                       "Multi-camera calibration from circle-grid images: intrinsics, stereo, Ceres bundle adjustment, "
                       "table frame (topspin calibrate --help)",
                       topspin::vision::run_calibrate_command);
#ifdef TOPSPIN_HAVE_SPIN_TRAIN
  // Only where libtorch and the rendered logo set (Embree) are built (logo_cnn/CMakeLists.txt).
  registry.add_command("spin-train",
                       "Train the logo CNN (visibility and ball pose from spin-camera crops) on rendered crops "
                       "(topspin spin-train --help)",
                       topspin::logo_cnn::spin_train_command);
  registry.add_command("spin-eval", "Score a logo CNN model file on rendered spin-camera crops (topspin spin-eval --help)",
                       topspin::logo_cnn::spin_eval_command);
#endif
}
