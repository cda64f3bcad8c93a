// Shared helpers of the estimation/eval node tests: the built plugins (core, estimation, eval),
// a scripted observation source node, synthetic flights of the estimators' own flight model
// (the node tests check the plumbing and the bad-input behaviour; accuracy against a DIFFERENT
// physics is the A/B evaluation's job), and a runner that captures every delivered packet.
#pragma once

#include <cmath>
#include <map>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "../framework/graph_builder.h"
#include "topspin/domain/ball_physics.h"
#include "topspin/graph.h"
#include "topspin/messages.h"
#include "topspin/plugin_loader.h"
#include "topspin/runtime.h"

namespace topspin::est_test {

inline PluginSet& plugins() {
  static PluginSet* set = [] {
    auto* s = new PluginSet();
    for (const char* name : {"core", "estimation", "eval"})
      s->load_file(std::string(TOPSPIN_TEST_PLUGIN_DIR) + "/libtopspin-" + name + ".so");
    return s;
  }();
  return *set;
}

struct ScriptedObservation {
  double t = 0;  // s (stamp)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  std::int64_t flight = -1;
};

// Scripts the test source plays, by name.
inline std::map<std::string, std::vector<ScriptedObservation>>& scripts() {
  static std::map<std::string, std::vector<ScriptedObservation>> s;
  return s;
}

// test/ObservationPlayer: publishes the observations of scripts()[script] at their stamps.
class ObservationPlayer final : public Node {
 public:
  static constexpr Output<msg::BallObservation> kOut{"observations", "scripted observations"};
  static NodeSpec spec() {
    return NodeSpec("test/ObservationPlayer", "plays a scripted list of observations")
        .output(kOut)
        .param(ParamSpec::text("script", "").doc("name in scripts()"));
  }
  void configure(NodeContext& ctx) override { obs_ = scripts().at(ctx.params().text("script")); }
  void start(NodeContext& ctx) override {
    if (obs_.empty()) {
      ctx.finish();
      return;
    }
    ctx.call_at(Time::from_seconds(obs_.front().t), [this, &ctx] { play(ctx); });
  }

 private:
  void play(NodeContext& ctx) {
    while (i_ < obs_.size() && Time::from_seconds(obs_[i_].t) <= ctx.now()) {
      msg::BallObservation o;
      o.position = obs_[i_].position;
      o.flight = obs_[i_].flight;
      ctx.publish(kOut, Time::from_seconds(obs_[i_].t), o);
      ++i_;
    }
    if (i_ < obs_.size())
      ctx.call_at(Time::from_seconds(obs_[i_].t), [this, &ctx] { play(ctx); });
    else
      ctx.finish();
  }
  std::vector<ScriptedObservation> obs_;
  std::size_t i_ = 0;
};

// Scripted logo observations (the logo methods' output) for the spin-from-logo nodes.
struct ScriptedLogo {
  double t = 0;                                          // s (stamp)
  msg::LogoObservation logo;
};
inline std::map<std::string, std::vector<ScriptedLogo>>& logo_scripts() {
  static std::map<std::string, std::vector<ScriptedLogo>> s;
  return s;
}

// test/LogoPlayer: publishes the logo observations of logo_scripts()[script] at their stamps.
class LogoPlayer final : public Node {
 public:
  static constexpr Output<msg::LogoObservation> kOut{"logo", "scripted logo observations"};
  static NodeSpec spec() {
    return NodeSpec("test/LogoPlayer", "plays a scripted list of logo observations")
        .output(kOut)
        .param(ParamSpec::text("script", "").doc("name in logo_scripts()"));
  }
  void configure(NodeContext& ctx) override { items_ = logo_scripts().at(ctx.params().text("script")); }
  void start(NodeContext& ctx) override {
    if (items_.empty()) {
      ctx.finish();
      return;
    }
    ctx.call_at(Time::from_seconds(items_.front().t), [this, &ctx] { play(ctx); });
  }

 private:
  void play(NodeContext& ctx) {
    while (i_ < items_.size() && Time::from_seconds(items_[i_].t) <= ctx.now()) {
      ctx.publish(kOut, Time::from_seconds(items_[i_].t), items_[i_].logo);
      ++i_;
    }
    if (i_ < items_.size())
      ctx.call_at(Time::from_seconds(items_[i_].t), [this, &ctx] { play(ctx); });
    else
      ctx.finish();
  }
  std::vector<ScriptedLogo> items_;
  std::size_t i_ = 0;
};

// The estimators' flight model integrated finely (0.1 ms RK4, bounce model of eq. 3.8),
// sampled at `rate` from start.t, with Gaussian noise (seeded). Stops at the hitting plane.
struct SyntheticFlight {
  std::vector<ScriptedObservation> observations;
  domain::BallPrediction truth;  // the fine prediction from the start state
};

inline SyntheticFlight synthetic_flight(const domain::BallState& start, double noise, std::uint64_t seed,
                                        double rate = 150.0, std::int64_t flight = -1,
                                        const domain::BallFlightModel& model = domain::BallFlightModel(),
                                        const domain::TableGeometry& table = {}) {
  SyntheticFlight f;
  domain::PredictionOptions po;
  po.table = table;
  po.step = 1e-4;
  po.max_duration = 3.0;
  f.truth = domain::predict_to_plane(model, start, po);
  const auto& s = f.truth.samples;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  std::size_t j = 0;
  for (int k = 0;; ++k) {
    const double t = start.t + k / rate;
    while (j + 1 < s.size() && s[j + 1].t < t) ++j;
    if (j + 1 >= s.size()) break;
    const double a = (t - s[j].t) / (s[j + 1].t - s[j].t);
    const Eigen::Vector3d p = s[j].position + a * (s[j + 1].position - s[j].position);
    const Eigen::Vector3d e(n(rng), n(rng), n(rng));
    f.observations.push_back({t, p + (noise > 0 ? e : Eigen::Vector3d::Zero()), flight});
  }
  return f;
}

inline domain::BallState launch(const Eigen::Vector3d& p, const Eigen::Vector3d& v, const Eigen::Vector3d& w,
                                double t = 0.1) {
  domain::BallState s;
  s.t = t;
  s.position = p;
  s.velocity = v;
  s.spin = w;
  return s;
}

// A typical incoming ball from behind the opponent's end: it bounces at x = 0.6 m (80 rad/s backspin)
// to 1.1 m (150 rad/s topspin) and crosses the net 0.2-0.4 m high.
inline domain::BallState incoming(const Eigen::Vector3d& spin = Eigen::Vector3d::Zero(), double t = 0.1) {
  return launch(Eigen::Vector3d(2.9, 0.05, 0.3), Eigen::Vector3d(-4.8, -0.1, 1.9), spin, t);
}

struct Captured {
  std::mutex m;
  std::map<std::string, std::vector<Packet>> by_output;  // "node.port" -> packets, in delivery order
  // Packets of one output, deduplicated over its edges (the first edge's deliveries).
  template <class T>
  std::vector<std::pair<Time, T>> of(const std::string& output) {
    std::vector<std::pair<Time, T>> out;
    for (const auto& p : by_output[output]) out.emplace_back(p.stamp, p.get<T>());
    return out;
  }
};

inline topspin::testing::TestRegistry& registry() {
  static topspin::testing::TestRegistry* r = [] {
    auto* reg = new topspin::testing::TestRegistry(&plugins());
    reg->add<ObservationPlayer>();
    reg->add<LogoPlayer>();
    return reg;
  }();
  return *r;
}

// Parses, validates and runs a YAML graph; captures the packets of the first edge leaving each
// output.
inline RunResult run_yaml(const std::string& yaml, Captured* captured = nullptr,
                          const std::string& path = "/tmp/topspin_estimation_nodes_test.yaml") {
  const ResolvedGraph g = validate_graph(parse_graph_text(yaml, path), registry());
  RunOptions o;
  if (captured) {
    std::map<std::string, std::string> first_edge;
    for (const auto& e : g.edges) {
      const std::string out = e.from_node + "." + e.from_port;
      if (!first_edge.count(out)) first_edge[out] = e.name;
    }
    o.on_delivery = [captured, first_edge](const EdgeDef& e, const Packet& p) {
      const std::string out = e.from_node + "." + e.from_port;
      auto it = first_edge.find(out);
      if (it == first_edge.end() || it->second != e.name) return;
      std::lock_guard<std::mutex> lock(captured->m);
      captured->by_output[out].push_back(p);
    };
  }
  return run_graph(g, o);
}

// Every number of a message finite?
inline bool finite(const msg::BallState& s) {
  return s.position.allFinite() && s.velocity.allFinite() && s.spin.allFinite() && s.covariance.allFinite();
}
inline bool finite(const msg::PredictedTrajectory& t) {
  bool ok = t.bounce_point.allFinite() && t.hitting_point.allFinite() && t.hitting_velocity.allFinite() &&
            t.hitting_spin.allFinite() && std::isfinite(t.hitting_plane_x);
  for (const auto& s : t.samples) ok = ok && s.position.allFinite() && s.velocity.allFinite();
  return ok;
}

}  // namespace topspin::est_test
