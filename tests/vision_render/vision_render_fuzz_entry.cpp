// Fuzz entry point of the ball detectors (see vision_render_fuzz_entry.h).
#include "vision_render_fuzz_entry.h"

#include <opencv2/core.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>

#include "topspin/vision/detector_2018.h"
#include "topspin/vision/detector_red_difference.h"

namespace topspin::vision::testing {
namespace {

class Bytes {
 public:
  Bytes(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  std::uint8_t next() { return n_ ? d_[i_++ % n_] : 0; }
  bool left() const { return i_ < n_; }

 private:
  const std::uint8_t* d_;
  std::size_t n_;
  std::size_t i_ = 0;
};

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_ball_detectors: %s: %s\n", what, detail.c_str());
  std::abort();
}

void check(const BallDetector& det, const DetectionResult& r, const cv::Mat& frame) {
  if (r.status == DetectionStatus::kBadFrame) {
    if (r.message.rfind(det.camera_id() + " frame ", 0) != 0) finding("bad frame message", r.message);
    return;
  }
  if (r.status == DetectionStatus::kFound) {
    if (!r.ball) finding("found without ball", det.name());
    const auto& p = r.ball->pixel;
    if (!p.allFinite() || !std::isfinite(r.ball->radius_px) || !std::isfinite(r.ball->score)) {
      finding("non-finite detection", det.name());
    }
    if (p.x() < -0.5 || p.y() < -0.5 || p.x() > frame.cols - 0.5 || p.y() > frame.rows - 0.5) {
      finding("detection outside the image", det.name());
    }
  } else if (r.ball) {
    finding("ball without kFound", det.name());
  }
}

}  // namespace

int fuzz_ball_detectors(const std::uint8_t* data, std::size_t size) {
  if (size < 6) return 0;
  Bytes in(data, size);
  const int w = 1 + in.next() % 96;
  const int h = 1 + in.next() % 80;
  const std::uint8_t flags = in.next();
  DetectorCommonOptions common;
  common.frame_gap = 1 + in.next() % 8;
  common.use_roi = flags & 1;
  common.retry_full_frame_on_roi_miss = flags & 2;
  common.copy_frames = flags & 4;
  if (flags & 8) {
    common.expected_width = w;
    common.expected_height = h;
  }
  common.roi.roi_width = 1 + in.next() % 64;
  common.roi.roi_height = 1 + in.next() % 64;
  UpdatedDetectorOptions up;
  up.common = common;
  up.red_difference_threshold = in.next() % 255;
  up.split.enabled = flags & 16;
  Detector2018Options old;
  old.common = common;
  std::unique_ptr<BallDetector> detectors[2] = {std::make_unique<RedDifferenceBallDetector>("fz0", up),
                                                std::make_unique<BallDetector2018>("fz1", old)};
  double t = 0;
  const int frames = 2 + in.next() % 14;
  for (int f = 0; f < frames && in.left(); ++f) {
    const std::uint8_t kind = in.next();
    cv::Mat frame;
    if (kind < 200) {
      frame.create(h, w, CV_8UC3);
    } else if (kind < 215) {
      frame.create(1 + in.next() % 80, 1 + in.next() % 96, CV_8UC3);  // another size
    } else if (kind < 230) {
      frame.create(h, w, CV_8UC1);
    } else if (kind < 240) {
      frame.create(h, w, CV_16UC3);
    }  // else: empty
    if (!frame.empty()) {
      // Content: a background level plus fuzzer bytes, so moving blobs appear.
      const std::uint8_t base = in.next();
      std::uint8_t* p = frame.data;
      const std::size_t n = frame.total() * frame.elemSize();
      for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<std::uint8_t>(base + ((i % 7 == 0) ? in.next() : 0));
    }
    const std::uint8_t tk = in.next();
    if (tk < 220) {
      t += (1 + tk % 20) / 1000.0;
    } else if (tk < 235) {
      t -= 0.001;  // backwards
    } else if (tk < 245) {
      t = std::numeric_limits<double>::quiet_NaN();
    }  // else: repeated
    for (auto& det : detectors) {
      const DetectionResult r = det->detect(frame, t);
      check(*det, r, frame);
    }
    if (std::isnan(t)) t = f * 0.01;
  }
  return 0;
}

}  // namespace topspin::vision::testing
