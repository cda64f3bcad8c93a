// Shared helpers of the logo node tests: the build's core and vision plugins, test/Probe, and two
// test sources that publish what a test put in them: test/FrameSource (camera frames) and
// test/CropSource (ball crops), each packet at its own stamp.
#pragma once

#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "../framework/node_test_support.h"
#include "topspin/messages.h"

namespace topspin::logo::test {

using topspin::testing::from;
using topspin::testing::read_file;
using topspin::testing::write_file;

template <class M>
std::vector<std::pair<Time, M>>& queued() {
  static std::vector<std::pair<Time, M>> q;
  return q;
}

// Publishes queued<M>() in order, each at its stamp.
template <class M, const char* kType>
class QueueSource final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec(kType, "publishes what the test queued").add_output(PortSpec{"out", std::string(M::kTypeName), "queued"});
  }
  void configure(NodeContext&) override {}
  void start(NodeContext& ctx) override { next(ctx); }

 private:
  void next(NodeContext& ctx) {
    if (i_ >= queued<M>().size()) {
      ctx.finish();
      return;
    }
    const auto item = queued<M>()[i_++];
    ctx.call_at(std::max(ctx.now(), item.first), [this, &ctx, item] {
      ctx.publish_packet("out", make_packet<M>(item.first, item.second));
      next(ctx);
    });
  }
  std::size_t i_ = 0;
};

inline constexpr char kFrameSourceType[] = "test/FrameSource";
inline constexpr char kCropSourceType[] = "test/CropSource";
using FrameSource = QueueSource<msg::CameraFrame, kFrameSourceType>;
using CropSource = QueueSource<msg::BallCrop, kCropSourceType>;

inline topspin::testing::NodeTestBench& bench() {
  static auto* b = [] {
    auto* bench = new topspin::testing::NodeTestBench({"core", "vision"}, "vision_logo_nodes");
    bench->registry().add<FrameSource>();
    bench->registry().add<CropSource>();
    return bench;
  }();
  return *b;
}

inline SharedBytes bytes_of(const cv::Mat& img) {
  auto b = std::make_shared<std::vector<std::uint8_t>>(img.total() * img.elemSize());
  const std::size_t row = img.cols * img.elemSize();
  for (int y = 0; y < img.rows; ++y) std::memcpy(b->data() + y * row, img.ptr(y), row);
  return b;
}

// A crop message of `img` (CV_8UC3 or CV_8UC1) with distinct metadata for frame k.
inline msg::BallCrop crop_message(const cv::Mat& img, std::int64_t k, bool with_pose) {
  msg::BallCrop c;
  c.camera_id = "overhead";
  c.frame_sequence = 100 + k;
  c.flight = k / 4;
  c.width = img.cols;
  c.height = img.rows;
  c.step = static_cast<int>(img.cols * img.elemSize());
  c.encoding = img.channels() == 3 ? "bgr8" : "mono8";
  c.exposure = Duration::nanoseconds(250000);
  c.origin_px = Eigen::Vector2d(400.25 + k / 3.0, 100.0 / 7.0);
  c.ball_center_px = Eigen::Vector2d(31.5 + 0.1 * k, 31.5 - 1.0 / 3.0);
  c.ball_radius_px = 22.0 + std::sqrt(2.0) * k / 10.0;
  if (with_pose) c.table_from_view = Eigen::Quaterniond(Eigen::AngleAxisd(0.3 + k, Eigen::Vector3d(1, 2, 3).normalized()));
  c.data = bytes_of(img);
  return c;
}

}  // namespace topspin::logo::test
