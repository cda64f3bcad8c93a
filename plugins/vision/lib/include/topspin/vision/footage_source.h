// Real footage: frames of one camera from a video file or an image folder, with timestamps,
// as 8-bit BGR images stamped with their exposure time, so the detectors run on recordings
// exactly as on rendered frames .
//
// Consumes: a path (a video file OpenCV's VideoCapture can open, or a folder of images read
// with cv::imread in file-name order: png, jpg, jpeg, bmp, tif, tiff, pgm, ppm), timestamps
// from a CSV file (one line per frame: `t` or `frame,t`, seconds, strictly increasing; header
// and '#' comments allowed) or a fixed frame rate (the calibration's fps; for videos 0 means the
// container's rate), the camera's exposure time and, from the calibration, the expected image
// size.
// Produces: one FootageResult per call of next(): a frame (BGR, CV_8UC3; grey, BGRA and 16-bit
// inputs are converted: 16-bit values are scaled by 1/256), a skip with a message naming the
// camera and the frame (empty or corrupt image, size that does not match the calibration), an
// error (with on_bad_frame = kError, or a frame without a timestamp), or the end.
// No global state; the only I/O is reading the footage and the timestamp file.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "topspin/domain/camera_model.h"

namespace topspin::vision {

struct FootageOptions {
  // Camera id, used in every message and stamped on the frames.
  std::string camera_id;
  // Video file or image folder.
  std::string path;
  // Optional timestamp CSV (see above). Empty: fixed rate.
  std::string timestamps_csv;
  // Fixed frame rate (frames per second) when there is no timestamp file. 0: the video
  // container's rate (an image folder then needs timestamps or fps > 0). Default 0.
  double fps = 0;
  // Time of the first frame with a fixed rate (s). Default 0.
  double start_time_s = 0;
  // Exposure time stamped on every frame (s). Default 0.002.
  double exposure_s = 0.002;
  // Expected frame size (from the calibration); 0 = do not check. Default 0.
  int expected_width = 0, expected_height = 0;
  // What a bad frame (unreadable, wrong size) produces: a skip (default) or an error.
  enum class BadFrame { kSkip, kError } on_bad_frame = BadFrame::kSkip;
  // Video only: after this many consecutive frames that fail to decode before the container's
  // frame count is reached, the source ends with an error. Default 10.
  int max_consecutive_decode_failures = 10;
};

// Options for a calibrated camera: id, fps, exposure and image size taken from the model.
FootageOptions footage_options_for(const domain::CameraModel& camera, const std::string& path);

struct FootageFrame {
  cv::Mat bgr;              // CV_8UC3
  double t = 0;             // s
  double exposure_s = 0;    // s
  int index = 0;            // 0-based frame number in the source
  std::string camera_id;
  std::string name;         // file name (image folder) or "frame N" (video)
};

enum class FootageStatus { kFrame, kSkipped, kEnd, kError };

struct FootageResult {
  FootageStatus status = FootageStatus::kEnd;
  FootageFrame frame;       // valid for kFrame
  std::string message;      // for kSkipped and kError: "camera cam0, frame 12 (img_012.png): ..."
};

// Timestamps from CSV text (`t` or `frame,t` per line). Throws std::runtime_error
// "source:line: problem" for a bad number, a frame number out of order, or times that do not
// strictly increase.
std::vector<double> parse_frame_timestamps(const std::string& text, const std::string& source_name);

class FootageSource {
 public:
  // Opens the footage and reads the timestamps. Throws std::runtime_error naming the camera and
  // the path if the path does not exist, the video cannot be opened, a folder holds no image, or
  // the timestamp file is bad; std::invalid_argument for inconsistent options.
  explicit FootageSource(FootageOptions options);
  ~FootageSource();
  FootageSource(FootageSource&&) noexcept;
  FootageSource& operator=(FootageSource&&) noexcept;

  FootageResult next();
  // Frames in the source if known (image folder, or the container's count), else -1.
  int frame_count() const;
  const FootageOptions& options() const { return options_; }

 private:
  FootageResult bad_frame(int index, const std::string& name, const std::string& problem);
  FootageResult deliver(cv::Mat image, int index, const std::string& name);

  FootageOptions options_;
  bool is_video_ = false;
  std::vector<std::string> files_;  // image folder
  std::unique_ptr<cv::VideoCapture> video_;
  int video_frames_ = -1;
  double video_fps_ = 0;
  std::vector<double> timestamps_;
  int next_index_ = 0;
  int decode_failures_ = 0;
  bool ended_ = false;
};

}  // namespace topspin::vision
