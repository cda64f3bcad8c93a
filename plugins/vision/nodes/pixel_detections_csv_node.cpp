// vision/PixelDetectionsCsv — a source of per-camera pixel detections read from a CSV file
// (`t, camera, u, v`, one detection per line), so the triangulation can be evaluated on other
// labs' datasets.
//
//   produces  detections : topspin.BallDetection                  every line, in time order
//                          (found = true, frame_sequence = the camera's running count)
//             bundles    : topspin.Bundle[topspin.BallDetection]  the lines grouped into
//                          instants (what core/Synchronizer would give), for vision/Triangulation
//   params    file, tolerance, time_origin (first | file), start_time
//
// Format and grouping: plugins/vision/lib/include/topspin/vision/triangulation_csv.h — `t` in
// seconds (any origin), the camera id as in the calibration file, u, v distorted pixels; an
// optional header, blank lines and '#' comments; a group opens at its earliest detection and
// takes every later one within `tolerance`, one per camera; its stamp is the mean of its members'
// times. Every detection is published at its time, a bundle when its last member is due (run
// time = t - t_first + start_time with time_origin = first, t + start_time with file).
// Bad input: an unreadable file, a line with the wrong number of fields, a number that does not
// parse or is not finite, an empty camera id, or (time_origin = file) a negative time fail at
// start with "file:line: problem".
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <topspin/messages.h>
#include <topspin/plugin.h>

#include "topspin/vision/triangulation_csv.h"

namespace topspin::vision::nodes {
namespace {

constexpr Output<msg::BallDetection> kDetections{"detections", "Every detection of the file, in time order."};
constexpr Output<BundleOf<msg::BallDetection>> kBundles{"bundles", "Detections grouped into instants."};

class PixelDetectionsCsvNode final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec("vision/PixelDetectionsCsv",
                    "Source: per-camera pixel detections from a CSV file (t, camera, u, v), as detections and as "
                    "bundles of one instant.")
        .output(kDetections)
        .output(kBundles)
        .param(ParamSpec::path("file").required().must_exist().doc("CSV file: t, camera, u, v per line."))
        .param(ParamSpec::real("tolerance", 0.002)
                   .unit("s")
                   .range(0, 10)
                   .doc("Detections of different cameras within this of a group's first one form one instant."))
        .param(ParamSpec::choice("time_origin", "first", {"first", "file"})
                   .doc("first: the earliest detection is published at start_time; file: at its own t (+ "
                        "start_time), which must then be >= 0."))
        .param(ParamSpec::real("start_time", 0.0).unit("s").range(0, 1e9).doc("Run time of the time origin."))
        .doc("See docs/vision-nodes.md.");
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    const std::string file = p.text("file");
    std::vector<PixelDetection> rows = read_pixel_detections_csv(file);  // throws "file:line: problem"
    std::stable_sort(rows.begin(), rows.end(), [](const PixelDetection& a, const PixelDetection& b) { return a.t < b.t; });
    const double start = p.real("start_time");
    const bool rebase = p.text("time_origin") == "first";
    const double origin = rebase && !rows.empty() ? rows.front().t : 0.0;
    auto run_time = [&](const PixelDetection& d) {
      const double t = d.t - origin + start;
      if (!(t >= 0) || t > 1e9) {
        throw std::runtime_error(file + ":" + std::to_string(d.line) + ": time " + std::to_string(d.t) +
                                 " s lies before the run's start (use time_origin: first)");
      }
      return Time::from_seconds(t);
    };
    std::map<std::string, std::int64_t> sequence;
    for (const auto& d : rows) {
      Item item;
      item.at = run_time(d);
      item.stamp = item.at;
      item.detection.camera_id = d.camera;
      item.detection.frame_sequence = sequence[d.camera]++;
      item.detection.found = true;
      item.detection.pixel = Eigen::Vector2d(d.u, d.v);
      item.detection.score = 1;
      items_.push_back(std::move(item));
    }
    for (const auto& g : group_by_time(rows, p.real("tolerance"))) {
      Item item;
      item.bundle = true;
      item.stamp = Time::from_seconds(g.t - origin + start);
      Time last = item.stamp;
      for (const auto& d : g.detections) {
        const Time at = run_time(d);
        last = std::max(last, at);
        msg::BallDetection det;
        det.camera_id = d.camera;
        det.found = true;
        det.pixel = Eigen::Vector2d(d.u, d.v);
        det.score = 1;
        item.members.sources.push_back(d.camera);
        item.members.items.push_back(make_packet(at, std::move(det)));
      }
      item.at = last;
      items_.push_back(std::move(item));
    }
    // One time-ordered list; at equal times the detections go before the bundle they complete.
    std::stable_sort(items_.begin(), items_.end(), [](const Item& a, const Item& b) {
      return a.at < b.at || (a.at == b.at && !a.bundle && b.bundle);
    });
    groups_ = 0;
    for (const auto& i : items_) groups_ += i.bundle ? 1 : 0;
  }

  void start(NodeContext& ctx) override { schedule(ctx); }

  void stop(NodeContext& ctx) override {
    ctx.report("detections", static_cast<std::int64_t>(items_.size() - groups_));
    ctx.report("bundles", static_cast<std::int64_t>(groups_));
    ctx.report("published", static_cast<std::int64_t>(next_));
  }

 private:
  struct Item {
    Time at, stamp;
    bool bundle = false;
    msg::BallDetection detection;
    Bundle members;
  };

  void schedule(NodeContext& ctx) {
    if (next_ >= items_.size()) {
      ctx.finish();
      return;
    }
    ctx.call_at(std::max(ctx.now(), items_[next_].at), [this, &ctx] {
      while (next_ < items_.size() && items_[next_].at <= ctx.now()) {
        Item& i = items_[next_++];
        if (i.bundle) {
          ctx.publish(kBundles, i.stamp, std::move(i.members));
        } else {
          ctx.publish(kDetections, i.stamp, std::move(i.detection));
        }
      }
      schedule(ctx);
    });
  }

  std::vector<Item> items_;
  std::size_t next_ = 0, groups_ = 0;
};

}  // namespace

TOPSPIN_REGISTER_NODE(PixelDetectionsCsvNode);

}  // namespace topspin::vision::nodes
