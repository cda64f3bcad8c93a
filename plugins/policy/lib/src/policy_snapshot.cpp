#include "topspin/policy/policy_snapshot.h"

#include <ceres/jet.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace topspin::policy {
namespace {

using Jet3 = ceres::Jet<double, 3>;

template <class T>
T activate(const T& x, Activation a) {
  using std::exp;
  using std::tanh;
  switch (a) {
    case Activation::kTanh: return tanh(x);
    case Activation::kRelu: return x > T(0.0) ? x : T(0.0);
    case Activation::kElu: return x > T(0.0) ? x : exp(x) - T(1.0);
  }
  return x;
}

// Forward pass for any scalar (double or Jet). Weights are double.
template <class T>
std::vector<T> forward_any(const Mlp& net, const std::vector<T>& input) {
  std::vector<T> x = input, y;
  for (std::size_t l = 0; l < net.layers.size(); ++l) {
    const DenseLayer& L = net.layers[l];
    const Eigen::Index rows = L.weight.rows(), cols = L.weight.cols();
    y.assign(static_cast<std::size_t>(rows), T(0.0));
    for (Eigen::Index i = 0; i < rows; ++i) {
      T acc(L.bias(i));
      for (Eigen::Index j = 0; j < cols; ++j) acc += L.weight(i, j) * x[static_cast<std::size_t>(j)];
      y[static_cast<std::size_t>(i)] = (l + 1 < net.layers.size()) ? activate(acc, net.activation) : acc;
    }
    x.swap(y);
  }
  return x;
}

}  // namespace

std::string to_string(Algorithm a) {
  switch (a) {
    case Algorithm::kAprg: return "aprg";
    case Algorithm::kPrg: return "prg";
    case Algorithm::kDdpg: return "ddpg";
    case Algorithm::kTd3: return "td3";
  }
  return "?";
}

Algorithm algorithm_from_string(const std::string& name) {
  if (name == "aprg" || name == "APRG") return Algorithm::kAprg;
  if (name == "prg" || name == "PRG") return Algorithm::kPrg;
  if (name == "ddpg" || name == "DDPG") return Algorithm::kDdpg;
  if (name == "td3" || name == "TD3") return Algorithm::kTd3;
  throw std::invalid_argument("unknown algorithm '" + name + "' (aprg, prg, ddpg, td3)");
}

std::string to_string(Activation a) {
  switch (a) {
    case Activation::kTanh: return "tanh";
    case Activation::kRelu: return "relu";
    case Activation::kElu: return "elu";
  }
  return "?";
}

Activation activation_from_string(const std::string& name) {
  if (name == "tanh") return Activation::kTanh;
  if (name == "relu") return Activation::kRelu;
  if (name == "elu") return Activation::kElu;
  throw std::invalid_argument("unknown activation '" + name + "' (tanh, relu, elu)");
}

Eigen::VectorXd Mlp::forward(const Eigen::VectorXd& x) const {
  Eigen::VectorXd h = x;
  for (std::size_t l = 0; l < layers.size(); ++l) {
    Eigen::VectorXd z = layers[l].weight * h + layers[l].bias;
    if (l + 1 < layers.size())
      for (Eigen::Index i = 0; i < z.size(); ++i) z(i) = activate(z(i), activation);
    h = std::move(z);
  }
  return h;
}

void PolicySnapshot::validate() const {
  box.validate();
  auto fail = [](const std::string& m) { throw std::invalid_argument("policy snapshot: " + m); };
  auto check_norm = [&](const Normalizer& n, int size, const char* what) {
    if (n.mean.size() != size || n.scale.size() != size) fail(std::string(what) + " normaliser has the wrong size");
    if (!n.mean.allFinite() || !n.scale.allFinite() || (n.scale.array() <= 0).any())
      fail(std::string(what) + " normaliser needs finite values and positive scales");
  };
  auto check_net = [&](const Mlp& m, int in, int out, const char* what) {
    if (m.layers.empty()) fail(std::string(what) + " has no layers");
    if (m.input_size() != in || m.output_size() != out)
      fail(std::string(what) + " has input " + std::to_string(m.input_size()) + " / output " +
           std::to_string(m.output_size()) + ", expected " + std::to_string(in) + " / " + std::to_string(out));
    for (std::size_t l = 0; l < m.layers.size(); ++l) {
      const auto& L = m.layers[l];
      if (L.bias.size() != L.weight.rows()) fail(std::string(what) + " layer bias size mismatch");
      if (l > 0 && L.weight.cols() != m.layers[l - 1].weight.rows()) fail(std::string(what) + " layer sizes do not chain");
      if (!L.weight.allFinite() || !L.bias.allFinite()) fail(std::string(what) + " has non-finite weights");
    }
  };
  check_norm(state_norm, kStateDim, "state");
  check_norm(goal_norm, kGoalDim, "goal");
  check_norm(action_norm, kActionDim, "action");
  const bool param = parametrized_reward(algorithm);
  check_norm(target_norm, param ? kOutcomeDim : 1, "target");
  check_net(actor, kStateDim + kGoalDim, kActionDim, "actor");
  if (algorithm == Algorithm::kTd3 || algorithm == Algorithm::kDdpg) {
    const std::size_t n_critics = algorithm == Algorithm::kTd3 ? 2 : 1;
    if (critics.size() != n_critics) fail("expected " + std::to_string(n_critics) + " critic(s)");
  } else if (critics.empty() || critics.size() > 16) {
    fail("expected 1-16 critics (the ensemble)");
  }
  for (const auto& c : critics)
    check_net(c, param ? kStateDim + kActionDim : kStateDim + kGoalDim + kActionDim, param ? kOutcomeDim : 1, "critic");
  if (!actor_offset.allFinite()) fail("actor offset not finite");
  if (!std::isfinite(height_weight) || !std::isfinite(post_opt_step) || post_opt_steps < 0) fail("bad post-optimisation settings");
}

ActionVector PolicySnapshot::actor_action(const StateVector& state, const GoalVector& goal) const {
  Eigen::VectorXd in(kStateDim + kGoalDim);
  in << state_norm.normalize(state), goal_norm.normalize(goal);
  const Eigen::VectorXd z = actor.forward(in);
  ActionVector u;
  for (int i = 0; i < kActionDim; ++i) u(i) = std::tanh(z(i) + actor_offset(i));
  return box.clamp(box.from_unit(u));
}

Eigen::Vector3d PolicySnapshot::reward_gradient_unit(const StateVector& state, const GoalVector& goal,
                                                     const ActionVector& action, double* reward) const {
  if (critics.empty()) throw std::logic_error("policy snapshot without a critic");
  const ActionVector u0 = box.to_unit(box.clamp(action));
  const Eigen::VectorXd sn = state_norm.normalize(state);
  const Eigen::VectorXd gn = goal_norm.normalize(goal);
  std::vector<Jet3> in;
  in.reserve(kStateDim + kGoalDim + kActionDim);
  for (int i = 0; i < kStateDim; ++i) in.emplace_back(sn(i));
  if (!parametrized_reward(algorithm))
    for (int i = 0; i < kGoalDim; ++i) in.emplace_back(gn(i));
  for (int i = 0; i < kActionDim; ++i) in.push_back((Jet3(u0(i), i) - action_norm.mean(i)) / action_norm.scale(i));
  std::vector<Jet3> out = forward_any(critics.front(), in);
  Jet3 r;
  if (parametrized_reward(algorithm)) {
    // The ensemble's mean prediction (one critic: itself).
    for (std::size_t c = 1; c < critics.size(); ++c) {
      const std::vector<Jet3> oc = forward_any(critics[c], in);
      for (std::size_t k = 0; k < out.size(); ++k) out[k] += oc[k];
    }
    if (critics.size() > 1)
      for (auto& v : out) v /= static_cast<double>(critics.size());
    const Jet3 qx = out[0] * target_norm.scale(0) + target_norm.mean(0);
    const Jet3 qy = out[1] * target_norm.scale(1) + target_norm.mean(1);
    const Jet3 qh = out[2] * target_norm.scale(2) + target_norm.mean(2);
    const Jet3 dx = Jet3(goal.x()) - qx, dy = Jet3(goal.y()) - qy;
    r = -sqrt(dx * dx + dy * dy + Jet3(kGoalDistanceEpsilon)) - height_weight * qh;
  } else {
    r = out[0] * target_norm.scale(0) + target_norm.mean(0);
  }
  if (reward) *reward = r.a;
  return Eigen::Vector3d(r.v(0), r.v(1), r.v(2));
}

double PolicySnapshot::predicted_reward(const StateVector& state, const GoalVector& goal, const ActionVector& action) const {
  if (parametrized_reward(algorithm)) {
    const OutcomeVector q = predicted_outcome(state, action);
    const double dx = goal.x() - q.x(), dy = goal.y() - q.y();
    return -std::sqrt(dx * dx + dy * dy + kGoalDistanceEpsilon) - height_weight * q.z();
  }
  Eigen::VectorXd in(kStateDim + kGoalDim + kActionDim);
  in << state_norm.normalize(state), goal_norm.normalize(goal), action_norm.normalize(box.to_unit(box.clamp(action)));
  return critics.front().forward(in)(0) * target_norm.scale(0) + target_norm.mean(0);
}

OutcomeVector PolicySnapshot::predicted_outcome(const StateVector& state, const ActionVector& action) const {
  if (!parametrized_reward(algorithm)) throw std::logic_error("predicted_outcome: the " + to_string(algorithm) +
                                                              " critic predicts the reward, not its parameters");
  Eigen::VectorXd in(kStateDim + kActionDim);
  in << state_norm.normalize(state), action_norm.normalize(box.to_unit(box.clamp(action)));
  Eigen::VectorXd out = critics.front().forward(in);
  for (std::size_t c = 1; c < critics.size(); ++c) out += critics[c].forward(in);
  out /= static_cast<double>(critics.size());
  return target_norm.denormalize(out);
}

ActionVector PolicySnapshot::post_optimize(const StateVector& state, const GoalVector& goal, const ActionVector& a0) const {
  ActionVector a = box.clamp(a0);
  if (post_opt_steps <= 0 || !parametrized_reward(algorithm) || critics.empty()) return a;
  double r = 0;
  Eigen::Vector3d grad = reward_gradient_unit(state, goal, a, &r);
  ActionVector u = box.to_unit(a);
  double eta = post_opt_step;
  for (int k = 0; k < post_opt_steps; ++k) {
    if (!grad.allFinite()) break;
    ActionVector u_new = (u + eta * grad).cwiseMax(-1.0).cwiseMin(1.0);
    const ActionVector a_new = box.clamp(box.from_unit(u_new));
    double r_new = 0;
    const Eigen::Vector3d g_new = reward_gradient_unit(state, goal, a_new, &r_new);
    if (std::isfinite(r_new) && r_new >= r) {
      u = box.to_unit(a_new);
      r = r_new;
      grad = g_new;
    } else {
      eta *= 0.5;
    }
  }
  return box.clamp(box.from_unit(u));
}

ActionVector PolicySnapshot::suggest(const StateVector& state, const GoalVector& goal, const ActionVector& noise) const {
  ActionVector a = actor_action(state, goal);
  if (noise.allFinite()) a += noise;
  a = box.clamp(a);
  if (algorithm == Algorithm::kAprg) a = post_optimize(state, goal, a);
  return a;
}

}  // namespace topspin::policy
