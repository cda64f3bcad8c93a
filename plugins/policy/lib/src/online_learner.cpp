#include "topspin/policy/online_learner.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace topspin::policy {

OnlineLearner::OnlineLearner(std::unique_ptr<Learner> learner, OnlineLearnerOptions options)
    : options_(std::move(options)), learner_(std::move(learner)), rng_(options_.exploration_seed) {
  if (!learner_) throw std::invalid_argument("online learner: no learner");
  if (options_.goals.empty()) throw std::invalid_argument("online learner: the goal schedule is empty");
  for (const auto& g : options_.goals)
    if (!g.allFinite()) throw std::invalid_argument("online learner: a goal is not finite");
  for (int i = 0; i < kStateDim; ++i)
    if (options_.state_mask(i) != 0.0 && options_.state_mask(i) != 1.0)
      throw std::invalid_argument("online learner: state_mask holds values other than 0 and 1");
  if (options_.queue_capacity < 1 || options_.pending_flights < 1)
    throw std::invalid_argument("online learner: queue_capacity and pending_flights must be >= 1");
  learner_options_ = learner_->options();
  current_ = learner_->snapshot();
  reported_ = learner_->episodes();
  if (options_.mode == OnlineLearnerOptions::Mode::kBackground) {
    ring_.resize(static_cast<std::size_t>(options_.queue_capacity) + 1);
    worker_ = std::thread([this] { worker_loop(); });
  }
}

OnlineLearner::~OnlineLearner() {
  stop();
  delete mailbox_.exchange(nullptr);
}

void OnlineLearner::take_snapshot() {
  if (PolicySnapshot* p = mailbox_.exchange(nullptr, std::memory_order_acq_rel))
    current_ = std::shared_ptr<const PolicySnapshot>(p);
}

void OnlineLearner::publish_snapshot(std::shared_ptr<const PolicySnapshot> s) {
  auto* fresh = new PolicySnapshot(*s);
  delete mailbox_.exchange(fresh, std::memory_order_acq_rel);  // an unread older one is dropped
}

ActionVector OnlineLearner::absolute_from(const StateVector& state, const ActionVector& learner_action,
                                         ActionVector* base) const {
  if (!options_.base_policy) return learner_options_.box.clamp(learner_action);
  *base = options_.base_policy(state);
  return options_.absolute_box.clamp(*base + learner_options_.box.clamp(learner_action));
}

ActionVector OnlineLearner::learner_from(const StateVector& state, const ActionVector& absolute) const {
  if (!options_.base_policy) return absolute;
  return learner_options_.box.clamp(absolute - options_.base_policy(state));
}

Suggestion OnlineLearner::suggest(std::int64_t flight, const StateVector& state, bool hold_action) {
  if (options_.mode == OnlineLearnerOptions::Mode::kBackground) take_snapshot();
  const LearnerOptions& lo = learner_options_;
  Suggestion out;
  auto it = pending_.find(flight);
  if (it == pending_.end()) {
    Pending p;
    const std::int64_t index = options_.goal_per_outcome ? report_calls_ : stroke_counter_;
    p.goal = options_.goals[static_cast<std::size_t>(index % static_cast<std::int64_t>(options_.goals.size()))];
    ++stroke_counter_;
    ++local_.strokes;
    const bool frozen = options_.mode == OnlineLearnerOptions::Mode::kFrozen;
    p.warmup = !frozen && (reported_ < lo.warmup_episodes || !current_->trained());
    std::normal_distribution<double> gauss(0.0, 1.0);
    const ActionVector& sigma = p.warmup ? lo.warmup_noise : lo.explore_noise;
    p.noise = ActionVector::Zero();
    if (!frozen)
      for (int i = 0; i < kActionDim; ++i) p.noise(i) = sigma(i) * gauss(rng_);
    it = pending_.emplace(flight, p).first;
    out.new_flight = true;
    while (static_cast<int>(pending_.size()) > options_.pending_flights) pending_.erase(pending_.begin());
  }
  Pending& p = it->second;
  p.state = state;
  if (!(hold_action && p.has_action)) {
    p.has_base = false;
    if (!state.allFinite()) {
      p.action = lo.box.clamp(lo.safe_action);
      if (options_.base_policy) p.action = options_.absolute_box.clamp(p.action);
    } else if (p.warmup || !current_->trained()) {
      p.action = absolute_from(state, lo.safe_action + p.noise, &p.decision_base);
      p.has_base = static_cast<bool>(options_.base_policy);
    } else {
      StateVector seen = masked(state);
      if (options_.state_clip_sigma > 0 && current_->state_norm.mean.size() == kStateDim) {
        const auto& n = current_->state_norm;
        for (int i = 0; i < kStateDim; ++i) {
          const double k = options_.state_clip_sigma * n.scale(i);
          seen(i) = std::clamp(seen(i), n.mean(i) - k, n.mean(i) + k);
        }
      }
      p.action = absolute_from(state, current_->suggest(seen, p.goal, p.noise), &p.decision_base);
      p.has_base = static_cast<bool>(options_.base_policy);
    }
    p.has_action = true;
    p.decision_state = state;
  }
  out.action = p.action;
  out.goal = p.goal;
  out.warmup = p.warmup || !current_->trained();
  out.policy_updates = current_->updates;
  return out;
}

void OnlineLearner::record_train(const TrainStats& st) {
  const auto ns = static_cast<std::int64_t>(st.seconds * 1e9);
  train_calls_.fetch_add(1, std::memory_order_relaxed);
  updates_.fetch_add(st.steps, std::memory_order_relaxed);
  train_ns_total_.fetch_add(ns, std::memory_order_relaxed);
  std::int64_t prev = train_ns_max_.load(std::memory_order_relaxed);
  while (ns > prev && !train_ns_max_.compare_exchange_weak(prev, ns, std::memory_order_relaxed)) {
  }
}

bool OnlineLearner::report(std::int64_t flight, const StrokeResult& result, const GoalVector* goal) {
  ++report_calls_;
  auto it = pending_.find(flight);
  if (it == pending_.end()) {
    ++local_.unknown_outcomes;
    return false;
  }
  const Pending p = it->second;
  pending_.erase(it);
  if (options_.mode == OnlineLearnerOptions::Mode::kFrozen) {
    ++local_.outcomes;
    if (!result.landed()) ++local_.failures;
    return true;
  }
  Transition t;
  t.goal = goal && goal->allFinite() ? *goal : p.goal;
  // The state the executed action was computed from (a held action's, not a later refinement's).
  const StateVector& decided = p.has_action && p.decision_state.allFinite() ? p.decision_state : p.state;
  t.state = masked(decided);
  if (!t.state.allFinite()) t.action = p.action;
  else if (p.has_base) t.action = learner_options_.box.clamp(p.action - p.decision_base);
  else t.action = learner_from(decided, p.action);
  t.failed = !result.landed() || !result.outcome.allFinite();
  t.outcome = t.failed ? failure_outcome(p.state) : result.outcome;
  if (!t.state.allFinite()) {
    ++local_.unknown_outcomes;  // a stroke on a non-finite state carries nothing to learn
    return false;
  }
  ++local_.outcomes;
  ++reported_;
  if (t.failed) ++local_.failures;
  if (options_.mode == OnlineLearnerOptions::Mode::kSynchronous) {
    learner_->add(t);
    const TrainStats st = learner_->train();
    if (st.steps > 0) {
      record_train(st);
      current_ = learner_->snapshot();
    }
    return true;
  }
  // kBackground: single-producer push.
  const std::size_t head = head_.load(std::memory_order_relaxed);
  const std::size_t next = (head + 1) % ring_.size();
  if (next == tail_.load(std::memory_order_acquire)) {
    ++local_.dropped;
    return true;
  }
  ring_[head] = t;
  head_.store(next, std::memory_order_release);
  wake_.fetch_add(1, std::memory_order_release);
  wake_.notify_one();
  return true;
}

bool OnlineLearner::discard(std::int64_t flight) {
  ++report_calls_;
  if (pending_.erase(flight) == 0) return false;
  ++local_.discarded;
  return true;
}

void OnlineLearner::worker_loop() {
  std::uint64_t seen = 0;
  for (;;) {
    wake_.wait(seen, std::memory_order_acquire);
    seen = wake_.load(std::memory_order_acquire);
    bool added = false;
    for (;;) {
      const std::size_t tail = tail_.load(std::memory_order_relaxed);
      if (tail == head_.load(std::memory_order_acquire)) break;
      learner_->add(ring_[tail]);
      tail_.store((tail + 1) % ring_.size(), std::memory_order_release);
      added = true;
    }
    if (stop_.load(std::memory_order_acquire)) break;
    if (added && learner_->warmed_up()) {
      training_.store(true, std::memory_order_release);
      const TrainStats st = learner_->train();
      training_.store(false, std::memory_order_release);
      if (st.steps > 0) {
        record_train(st);
        publish_snapshot(learner_->snapshot());
      }
    }
  }
}

void OnlineLearner::stop() {
  if (stopped_) return;
  stopped_ = true;
  if (worker_.joinable()) {
    stop_.store(true, std::memory_order_release);
    wake_.fetch_add(1, std::memory_order_release);
    wake_.notify_one();
    worker_.join();
    take_snapshot();
  }
}

Learner& OnlineLearner::learner() {
  if (options_.mode == OnlineLearnerOptions::Mode::kBackground && !stopped_)
    throw std::logic_error("online learner: the learner belongs to the worker thread until stop()");
  return *learner_;
}

OnlineStats OnlineLearner::stats() const {
  OnlineStats s = local_;
  s.train_calls = train_calls_.load(std::memory_order_relaxed);
  s.updates = updates_.load(std::memory_order_relaxed);
  s.train_seconds_total = static_cast<double>(train_ns_total_.load(std::memory_order_relaxed)) * 1e-9;
  s.train_seconds_max = static_cast<double>(train_ns_max_.load(std::memory_order_relaxed)) * 1e-9;
  return s;
}

}  // namespace topspin::policy
