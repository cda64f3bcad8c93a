// LearnerOptions: validation, per-algorithm defaults, JSON and key=value forms (no libtorch here).
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "topspin/policy/learner.h"

namespace topspin::policy {
namespace {

using nlohmann::json;

std::vector<double> parse_reals(const std::string& key, const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      throw std::invalid_argument("option " + key + ": '" + item + "' is not a number");
    }
    while (used < item.size() && item[used] == ' ') ++used;
    if (used != item.size()) throw std::invalid_argument("option " + key + ": '" + item + "' is not a number");
    out.push_back(v);
  }
  if (out.empty()) throw std::invalid_argument("option " + key + ": empty value");
  return out;
}

double parse_real(const std::string& key, const std::string& text) {
  const auto v = parse_reals(key, text);
  if (v.size() != 1) throw std::invalid_argument("option " + key + ": one number expected");
  return v[0];
}

long long parse_int(const std::string& key, const std::string& text) {
  const double v = parse_real(key, text);
  if (v != std::floor(v) || std::abs(v) > 9e15) throw std::invalid_argument("option " + key + ": an integer expected");
  return static_cast<long long>(v);
}

ActionVector parse_action(const std::string& key, const std::string& text) {
  const auto v = parse_reals(key, text);
  if (v.size() != 3) throw std::invalid_argument("option " + key + ": three numbers expected (yaw rad, pitch rad, speed m/s)");
  return ActionVector(v[0], v[1], v[2]);
}

GoalVector parse_goal(const std::string& key, const std::string& text) {
  const auto v = parse_reals(key, text);
  if (v.size() != 2) throw std::invalid_argument("option " + key + ": two numbers expected (x m, y m)");
  return GoalVector(v[0], v[1]);
}

std::vector<int> parse_layers(const std::string& key, const std::string& text) {
  std::vector<int> out;
  for (double v : parse_reals(key, text)) {
    if (v != std::floor(v) || v < 1 || v > 4096) throw std::invalid_argument("option " + key + ": layer widths are integers 1-4096");
    out.push_back(static_cast<int>(v));
  }
  return out;
}

std::string join(const std::vector<double>& v) {
  std::ostringstream o;
  o.precision(17);
  for (std::size_t i = 0; i < v.size(); ++i) o << (i ? "," : "") << v[i];
  return o.str();
}

json vec(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

}  // namespace

void LearnerOptions::validate() const {
  auto fail = [](const std::string& m) { throw std::invalid_argument("learner options: " + m); };
  auto check_layers = [&](const std::vector<int>& l, const char* what) {
    if (l.empty() || l.size() > 8) fail(std::string(what) + " needs 1-8 hidden layers");
    for (int w : l)
      if (w < 1 || w > 4096) fail(std::string(what) + " layer widths must be 1-4096");
  };
  check_layers(critic_hidden, "critic_hidden");
  check_layers(actor_hidden, "actor_hidden");
  if (critic_ensemble < 1 || critic_ensemble > 16) fail("critic_ensemble must be 1-16");
  for (double v : {critic_lr, actor_lr})
    if (!std::isfinite(v) || v <= 0 || v > 1) fail("learning rates must be in (0, 1]");
  if (!std::isfinite(lr_half_life) || lr_half_life < 0) fail("lr_half_life must be >= 0");
  if (!std::isfinite(lr_min_fraction) || lr_min_fraction <= 0 || lr_min_fraction > 1) fail("lr_min_fraction must be in (0, 1]");
  if (!outcome_loss_weights.allFinite() || (outcome_loss_weights.array() < 0).any() || outcome_loss_weights.sum() <= 0)
    fail("outcome_loss_weights must be >= 0 and not all 0");
  if (!std::isfinite(critic_weight_decay) || critic_weight_decay < 0) fail("critic_weight_decay must be >= 0");
  if (batch_size < 1 || batch_size > 65536) fail("batch_size must be 1-65536");
  if (train_steps < 0 || train_steps > 100000) fail("train_steps must be 0-100000");
  if (warmup_episodes < 1 || warmup_episodes > 100000) fail("warmup_episodes must be >= 1");
  box.validate();
  if (!safe_action.allFinite() || !box.contains(safe_action)) fail("safe_action must lie inside the action box");
  if (!warmup_noise.allFinite() || (warmup_noise.array() < 0).any()) fail("warmup_noise must be finite and >= 0");
  if (!explore_noise.allFinite() || (explore_noise.array() < 0).any()) fail("explore_noise must be finite and >= 0");
  if (post_opt_steps < 0 || post_opt_steps > 1000) fail("post_opt_steps must be 0-1000");
  if (!std::isfinite(post_opt_step) || post_opt_step <= 0) fail("post_opt_step must be > 0");
  if (!std::isfinite(height_weight) || height_weight < 0) fail("height_weight must be >= 0");
  goal_region.validate();
  if (!std::isfinite(goal_resample) || goal_resample < 0 || goal_resample > 1) fail("goal_resample must be in [0, 1]");
  if (policy_delay < 1 || policy_delay > 100) fail("policy_delay must be 1-100");
  if (buffer_capacity < 1 || buffer_capacity > 10000000) fail("buffer_capacity must be 1-10^7");
}

LearnerOptions default_options(Algorithm algorithm) {
  LearnerOptions o;
  o.algorithm = algorithm;
  switch (algorithm) {
    case Algorithm::kAprg:
      break;
    case Algorithm::kPrg:
      o.post_opt_steps = 0;
      break;
    case Algorithm::kDdpg:
    case Algorithm::kTd3:
      o.post_opt_steps = 0;
      o.goal_resample = 0;
      break;
  }
  return o;
}

OutcomeVector failure_outcome(const StateVector& state) { return OutcomeVector(state(0), state(1), 0.0); }

std::string options_to_json(const LearnerOptions& o) {
  json j;
  j["algorithm"] = to_string(o.algorithm);
  j["critic_hidden"] = o.critic_hidden;
  j["actor_hidden"] = o.actor_hidden;
  j["critic_ensemble"] = o.critic_ensemble;
  j["normalize_actions"] = o.normalize_actions ? 1 : 0;
  j["activation"] = to_string(o.activation);
  j["critic_lr"] = o.critic_lr;
  j["actor_lr"] = o.actor_lr;
  j["critic_weight_decay"] = o.critic_weight_decay;
  j["lr_half_life"] = o.lr_half_life;
  j["lr_min_fraction"] = o.lr_min_fraction;
  j["outcome_loss_weights"] = vec(o.outcome_loss_weights);
  j["batch_size"] = o.batch_size;
  j["train_steps"] = o.train_steps;
  j["warmup_episodes"] = o.warmup_episodes;
  j["box_lower"] = vec(o.box.lower);
  j["box_upper"] = vec(o.box.upper);
  j["safe_action"] = vec(o.safe_action);
  j["warmup_noise"] = vec(o.warmup_noise);
  j["explore_noise"] = vec(o.explore_noise);
  j["post_opt_steps"] = o.post_opt_steps;
  j["post_opt_step"] = o.post_opt_step;
  j["height_weight"] = o.height_weight;
  j["goal_lower"] = vec(o.goal_region.lower);
  j["goal_upper"] = vec(o.goal_region.upper);
  j["goal_resample"] = o.goal_resample;
  j["policy_delay"] = o.policy_delay;
  j["buffer_capacity"] = o.buffer_capacity;
  j["seed"] = o.seed;
  return j.dump(1);
}

LearnerOptions options_from_json(const std::string& text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string("learner options: not JSON: ") + e.what());
  }
  if (!j.is_object()) throw std::invalid_argument("learner options: a JSON object is expected");
  LearnerOptions o;
  // Options written before these keys existed describe learners trained without them.
  if (!j.contains("critic_ensemble")) o.critic_ensemble = 1;
  if (!j.contains("normalize_actions")) o.normalize_actions = false;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& key = it.key();
    const json& v = it.value();
    std::string value;
    if (v.is_string()) {
      value = v.get<std::string>();
    } else if (v.is_number_integer() || v.is_number_unsigned()) {
      value = std::to_string(v.get<long long>());
    } else if (v.is_number()) {
      std::ostringstream s;
      s.precision(17);
      s << v.get<double>();
      value = s.str();
    } else if (v.is_array()) {
      std::vector<double> d;
      for (const auto& e : v) {
        if (!e.is_number()) throw std::invalid_argument("learner options: " + key + " must hold numbers");
        d.push_back(e.get<double>());
      }
      value = join(d);
    } else {
      throw std::invalid_argument("learner options: " + key + " has an unsupported type");
    }
    if (key == "seed") {
      if (!v.is_number_unsigned() && !v.is_number_integer()) throw std::invalid_argument("learner options: seed must be an integer");
      o.seed = v.get<std::uint64_t>();
      continue;
    }
    set_option(o, key, value);
  }
  o.validate();
  return o;
}

std::vector<std::string> option_keys() {
  return {"algorithm",     "critic_hidden", "actor_hidden",  "critic_ensemble", "normalize_actions", "activation",     "critic_lr",
          "actor_lr",      "critic_weight_decay", "lr_half_life", "lr_min_fraction", "outcome_loss_weights", "batch_size", "train_steps", "warmup_episodes",
          "box_lower",     "box_upper",     "safe_action",   "warmup_noise",   "explore_noise",
          "post_opt_steps", "post_opt_step", "height_weight", "goal_lower",    "goal_upper",
          "goal_resample", "policy_delay",  "buffer_capacity", "seed"};
}

void set_option(LearnerOptions& o, const std::string& key, const std::string& value) {
  if (key == "algorithm") o.algorithm = algorithm_from_string(value);
  else if (key == "critic_hidden") o.critic_hidden = parse_layers(key, value);
  else if (key == "actor_hidden") o.actor_hidden = parse_layers(key, value);
  else if (key == "critic_ensemble") o.critic_ensemble = static_cast<int>(parse_int(key, value));
  else if (key == "normalize_actions") {
    const long long v = parse_int(key, value);
    if (v != 0 && v != 1) throw std::invalid_argument("option normalize_actions: 0 or 1 expected");
    o.normalize_actions = v == 1;
  } else if (key == "activation") o.activation = activation_from_string(value);
  else if (key == "critic_lr") o.critic_lr = parse_real(key, value);
  else if (key == "actor_lr") o.actor_lr = parse_real(key, value);
  else if (key == "critic_weight_decay") o.critic_weight_decay = parse_real(key, value);
  else if (key == "lr_half_life") o.lr_half_life = parse_real(key, value);
  else if (key == "lr_min_fraction") o.lr_min_fraction = parse_real(key, value);
  else if (key == "outcome_loss_weights") {
    const auto v = parse_reals(key, value);
    if (v.size() != 3) throw std::invalid_argument("option outcome_loss_weights: three numbers expected (x, y, h)");
    o.outcome_loss_weights = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  else if (key == "batch_size") o.batch_size = static_cast<int>(parse_int(key, value));
  else if (key == "train_steps") o.train_steps = static_cast<int>(parse_int(key, value));
  else if (key == "warmup_episodes") o.warmup_episodes = static_cast<int>(parse_int(key, value));
  else if (key == "box_lower") o.box.lower = parse_action(key, value);
  else if (key == "box_upper") o.box.upper = parse_action(key, value);
  else if (key == "safe_action") o.safe_action = parse_action(key, value);
  else if (key == "warmup_noise") o.warmup_noise = parse_action(key, value);
  else if (key == "explore_noise") o.explore_noise = parse_action(key, value);
  else if (key == "post_opt_steps") o.post_opt_steps = static_cast<int>(parse_int(key, value));
  else if (key == "post_opt_step") o.post_opt_step = parse_real(key, value);
  else if (key == "height_weight") o.height_weight = parse_real(key, value);
  else if (key == "goal_lower") o.goal_region.lower = parse_goal(key, value);
  else if (key == "goal_upper") o.goal_region.upper = parse_goal(key, value);
  else if (key == "goal_resample") o.goal_resample = parse_real(key, value);
  else if (key == "policy_delay") o.policy_delay = static_cast<int>(parse_int(key, value));
  else if (key == "buffer_capacity") o.buffer_capacity = static_cast<int>(parse_int(key, value));
  else if (key == "seed") {
    const long long s = parse_int(key, value);
    if (s < 0) throw std::invalid_argument("option seed: must be >= 0");
    o.seed = static_cast<std::uint64_t>(s);
  } else {
    throw std::invalid_argument("unknown learner option '" + key + "'");
  }
}

}  // namespace topspin::policy
