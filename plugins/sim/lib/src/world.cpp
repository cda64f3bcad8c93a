#include "topspin/sim/world.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace topspin::sim {

const char* to_string(LaunchStatus status) {
  switch (status) {
    case LaunchStatus::kAccepted: return "accepted";
    case LaunchStatus::kRejectedNonFinite: return "rejected: non-finite launch state or time";
    case LaunchStatus::kRejectedPast: return "rejected: launch time before the world's time";
    case LaunchStatus::kRejectedOutOfRange: return "rejected: launch outside the scene, too fast or spinning too fast";
  }
  return "unknown";
}

World::World(const WorldOptions& options, std::unique_ptr<BallSource> source)
    : options_(options), scene_(options.physics, options.scene), source_(std::move(source)),
      racket_(options.racket_track) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("WorldOptions: " + what); };
  const auto& o = options_;
  if (!(std::isfinite(o.step) && o.step > 0 && o.step <= 0.01)) bad("step must be in (0, 0.01] s");
  if (!std::isfinite(o.first_ball_time)) bad("first_ball_time must be finite");
  if (!(std::isfinite(o.next_ball_delay) && o.next_ball_delay >= 0)) bad("next_ball_delay must be >= 0");
  if (!(std::isfinite(o.max_ball_time) && o.max_ball_time > 0)) bad("max_ball_time must be > 0");
  if (!std::isfinite(o.opponent_hit_x) || !std::isfinite(o.opponent_hit_height)) bad("opponent hit conditions must be finite");
  if (o.sample_stride < 1) bad("sample_stride must be >= 1");
  if (!(std::isfinite(o.max_launch_speed) && o.max_launch_speed > 0 && std::isfinite(o.max_launch_spin) &&
        o.max_launch_spin >= 0)) {
    bad("launch limits must be > 0");
  }
  if (!(std::isfinite(o.racket_geometry.radius) && o.racket_geometry.radius > 0 &&
        std::isfinite(o.racket_geometry.thickness) && o.racket_geometry.thickness >= 0)) {
    bad("racket_geometry must be positive");
  }
  o.racket_materials.red.validate("WorldOptions.racket_materials.red");
  o.racket_materials.black.validate("WorldOptions.racket_materials.black");
  t0_ = 0.0;
  if (source_) request_next_ball(o.first_ball_time);
}

RacketTrack::PushStatus World::push_racket(const RacketState& state) { return racket_.push(state); }

bool World::plausible(const LaunchEvent& l) const {
  return options_.scene.bounds.contains(l.position) && l.velocity.norm() <= options_.max_launch_speed &&
         l.spin.norm() <= options_.max_launch_spin;
}

LaunchStatus World::launch(const LaunchEvent& launch) {
  if (!launch.is_finite()) return LaunchStatus::kRejectedNonFinite;
  if (launch.t < time() - 1e-12) return LaunchStatus::kRejectedPast;
  if (!plausible(launch)) return LaunchStatus::kRejectedOutOfRange;
  pending_ = launch;
  pending_new_rally_ = true;
  return LaunchStatus::kAccepted;
}

std::optional<BallState> World::ball() const {
  if (!in_play_) return std::nullopt;
  return ball_;
}

void World::request_next_ball(double earliest) {
  if (!source_ || source_exhausted_) return;
  auto l = source_->next_ball(earliest);
  for (int tries = 0; l && (!l->is_finite() || !plausible(*l)) && tries < 100; ++tries) l = source_->next_ball(earliest);
  if (!l || !l->is_finite() || !plausible(*l)) {
    source_exhausted_ = true;
    return;
  }
  if (l->t < time()) l->t = time();
  pending_ = *l;
  pending_new_rally_ = true;
}

WorldEvent World::make_event(EventType type, const BallState& after) const {
  WorldEvent e;
  e.t = after.t;
  e.type = type;
  e.ball = after;
  e.velocity_before = after.velocity;
  e.spin_before = after.spin;
  e.rally = rally_;
  e.flight = flight_;
  return e;
}

void World::start_ball(const LaunchEvent& l, bool new_rally, std::vector<WorldEvent>* events,
                       std::vector<TruthSample>* samples) {
  if (new_rally) {
    ++rally_;
    flight_ = 0;
  }
  ++flight_;
  ball_ = l.state();
  in_play_ = true;
  ball_start_time_ = l.t;
  robot_struck_last_ = false;
  robot_return_pending_ = false;
  opponent_may_play_ = false;
  opponent_done_ = false;
  if (events) {
    WorldEvent e = make_event(EventType::kLaunch, ball_);
    e.launch_kind = l.kind;
    e.label = l.label;
    e.spin_class = l.spin_class;
    events->push_back(std::move(e));
  }
  if (samples) samples->push_back(TruthSample{ball_, rally_, flight_});
}

void World::kill(double t) {
  in_play_ = false;
  request_next_ball(t + options_.next_ball_delay);
}

void World::advance_to(double t_end, std::vector<WorldEvent>* events, std::vector<TruthSample>* samples) {
  if (!std::isfinite(t_end)) return;
  while (time() + options_.step <= t_end + 1e-9 * options_.step) step_once(events, samples);
}

void World::step_once(std::vector<WorldEvent>* events, std::vector<TruthSample>* samples) {
  const double t_b = time() + options_.step;
  if (pending_ && pending_->t < t_b) {
    LaunchEvent l = *pending_;
    const bool new_rally = pending_new_rally_;
    pending_.reset();
    if (l.t < time()) l.t = time();
    start_ball(l, new_rally, events, samples);
  }
  if (!in_play_) {
    ++steps_;
    return;
  }
  const double dt = t_b - ball_.t;
  if (dt > 1e-15) {
    std::optional<RacketSpan> span;
    if (!racket_.empty()) {
      const auto r0 = racket_.at(ball_.t);
      const auto r1 = racket_.at(t_b);
      if (r0 && r1) {
        span = RacketSpan{*r0, *r1, options_.racket_geometry, options_.racket_materials};
      }
    }
    const StepOutcome out = scene_.step(ball_, dt, span ? &*span : nullptr);
    const auto& table = options_.scene.table;
    for (const auto& c : out.contacts) {
      switch (c.kind) {
        case ContactKind::kTable: {
          const bool opponent_half = c.before.position.x() >= table.net_x;
          WorldEvent e = make_event(opponent_half ? EventType::kBounceOpponentHalf : EventType::kBounceRobotHalf, c.after);
          e.velocity_before = c.before.velocity;
          e.spin_before = c.before.spin;
          e.regime = to_string(c.response.regime);
          if (events) events->push_back(e);
          if (robot_return_pending_) {
            robot_return_pending_ = false;
            opponent_may_play_ = opponent_half;
          } else if (opponent_may_play_ && opponent_half && !opponent_done_) {
            // Second bounce on the opponent's half before the opponent struck: a miss.
            opponent_may_play_ = false;
            opponent_done_ = true;
            if (events && source_ && source_->plays_back()) events->push_back(make_event(EventType::kOpponentMiss, c.after));
          }
          if (c.ball_at_rest && events) events->push_back(make_event(EventType::kBallAtRest, c.after));
          break;
        }
        case ContactKind::kNetCord:
        case ContactKind::kNetBody: {
          WorldEvent e = make_event(c.kind == ContactKind::kNetCord ? EventType::kNetCord : EventType::kNetBody, c.after);
          e.velocity_before = c.before.velocity;
          e.spin_before = c.before.spin;
          if (events) events->push_back(e);
          break;
        }
        case ContactKind::kRacket: {
          ++flight_;
          ball_start_time_ = c.t;
          robot_struck_last_ = true;
          robot_return_pending_ = true;
          opponent_may_play_ = false;
          opponent_done_ = false;
          WorldEvent e = make_event(EventType::kRacketHit, c.after);
          e.velocity_before = c.before.velocity;
          e.spin_before = c.before.spin;
          e.face = to_string(c.face);
          e.regime = to_string(c.response.regime);
          if (events) events->push_back(e);
          break;
        }
        case ContactKind::kFloor:
          if (events) events->push_back(make_event(EventType::kFloor, c.after));
          break;
        case ContactKind::kLeftScene:
          if (events) events->push_back(make_event(EventType::kLeftScene, c.after));
          break;
      }
    }
    ball_ = out.state;
    if (out.dead) {
      if (out.contacts.empty() && events) events->push_back(make_event(EventType::kLeftScene, ball_));
      if (samples) samples->push_back(TruthSample{ball_, rally_, flight_});
      ++steps_;
      kill(ball_.t);
      return;
    }
  }
  ball_.t = t_b;  // exact step boundary (no drift)
  ++steps_;
  if (samples && steps_ % options_.sample_stride == 0) samples->push_back(TruthSample{ball_, rally_, flight_});

  if (ball_.t - ball_start_time_ > options_.max_ball_time) {
    if (events) events->push_back(make_event(EventType::kTimeout, ball_));
    kill(ball_.t);
    return;
  }
  // The opponent's stroke.
  if (opponent_may_play_ && !opponent_done_ && source_ && source_->plays_back()) {
    const bool deep = ball_.position.x() >= options_.opponent_hit_x;
    const bool dropping = ball_.velocity.z() < 0 && ball_.position.z() < options_.opponent_hit_height;
    if (deep || dropping) {
      opponent_done_ = true;
      opponent_may_play_ = false;
      auto l = source_->play_back(ball_);
      if (l && l->is_finite() && plausible(*l)) {
        l->t = ball_.t;
        start_ball(*l, false, events, samples);
      } else if (events) {
        events->push_back(make_event(EventType::kOpponentMiss, ball_));
      }
    }
  }
}

}  // namespace topspin::sim
