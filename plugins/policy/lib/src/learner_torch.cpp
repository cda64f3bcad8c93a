// The libtorch side of the learner: networks as parameter tensors, Adam, minibatch updates,
// snapshot export, saving and loading. The only translation unit of the policy library that
// includes <torch/torch.h> (it takes ~20 s to compile).
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "topspin/policy/learner.h"

namespace topspin::policy {
namespace {

// A saved policy refused, with the file and the reason: passed on as it is by the outer handlers.
struct PolicyRefused : std::runtime_error {
  using std::runtime_error::runtime_error;
};

using nlohmann::json;
const auto kF64 = torch::TensorOptions().dtype(torch::kFloat64);

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

torch::Tensor activate(const torch::Tensor& x, Activation a) {
  switch (a) {
    case Activation::kTanh: return torch::tanh(x);
    case Activation::kRelu: return torch::relu(x);
    case Activation::kElu: return torch::elu(x);
  }
  return x;
}

// An MLP whose weights and biases live in one flat parameter tensor (one Adam state per network:
// the optimiser's per-tensor overhead dominates for networks this small). With K = `members` > 1
// it is an ensemble of K MLPs of the same shape evaluated in one batched matrix product per
// layer (torch::baddbmm), so an ensemble costs little more than one network. Layer l's weights
// are flat[offset[l] : offset[l] + K*out*in] as (K x out x in), its biases the next K*out numbers.
struct Net {
  torch::Tensor flat;  // requires grad
  std::vector<std::int64_t> in, out, offset;
  Activation act = Activation::kTanh;
  std::int64_t members = 1;

  std::size_t layers() const { return in.size(); }
  torch::Tensor weight(std::size_t l) const { return flat.narrow(0, offset[l], out[l] * in[l]).view({out[l], in[l]}); }
  torch::Tensor bias(std::size_t l) const { return flat.narrow(0, offset[l] + out[l] * in[l], out[l]); }
  torch::Tensor weights(std::size_t l) const {
    return flat.narrow(0, offset[l], members * out[l] * in[l]).view({members, out[l], in[l]});
  }
  torch::Tensor biases(std::size_t l) const {
    return flat.narrow(0, offset[l] + members * out[l] * in[l], members * out[l]).view({members, 1, out[l]});
  }
  // Member k's weight (out x in) and bias (out), views into flat.
  torch::Tensor member_weight(std::size_t l, std::int64_t k) const { return members == 1 ? weight(l) : weights(l).select(0, k); }
  torch::Tensor member_bias(std::size_t l, std::int64_t k) const {
    return members == 1 ? bias(l) : biases(l).select(0, k).view({out[l]});
  }
  // x: (B x in). One member: (B x out); K members: (K x B x out).
  torch::Tensor forward(const torch::Tensor& x) const {
    if (members == 1) {
      torch::Tensor h = x;
      for (std::size_t l = 0; l < layers(); ++l) {
        h = torch::addmm(bias(l), h, weight(l).t());
        if (l + 1 < layers()) h = activate(h, act);
      }
      return h;
    }
    torch::Tensor h = x.unsqueeze(0).expand({members, x.size(0), x.size(1)});
    for (std::size_t l = 0; l < layers(); ++l) {
      h = torch::baddbmm(biases(l), h, weights(l).transpose(1, 2));
      if (l + 1 < layers()) h = activate(h, act);
    }
    return h;
  }
  std::vector<torch::Tensor> parameters() const { return {flat}; }
  Mlp to_mlp(std::int64_t k = 0) const {
    Mlp m;
    m.activation = act;
    const auto f = flat.detach().contiguous();
    const double* p = f.data_ptr<double>();
    for (std::size_t l = 0; l < layers(); ++l) {
      DenseLayer L;
      const double* w = p + offset[l] + k * out[l] * in[l];
      const double* b = p + offset[l] + members * out[l] * in[l] + k * out[l];
      L.weight.resize(out[l], in[l]);
      for (std::int64_t i = 0; i < out[l]; ++i)
        for (std::int64_t j = 0; j < in[l]; ++j) L.weight(i, j) = w[i * in[l] + j];
      L.bias = Eigen::Map<const Eigen::VectorXd>(b, out[l]);
      m.layers.push_back(std::move(L));
    }
    return m;
  }
};

// PyTorch's default Linear initialisation, U(-1/sqrt(fan_in), 1/sqrt(fan_in)), drawn from our
// own generator; the last layer is scaled by `last_scale`. Member k of an ensemble is drawn
// from seeds[k] in the order of a single network (weights, then biases, layer by layer).
Net make_net(int in, const std::vector<int>& hidden, int out, Activation act, const std::vector<std::uint64_t>& seeds,
             double last_scale) {
  Net n;
  n.act = act;
  n.members = static_cast<std::int64_t>(seeds.size());
  const std::int64_t K = n.members;
  std::vector<int> sizes{in};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(out);
  std::int64_t total = 0;
  for (std::size_t l = 0; l + 1 < sizes.size(); ++l) {
    n.in.push_back(sizes[l]);
    n.out.push_back(sizes[l + 1]);
    n.offset.push_back(total);
    total += K * (static_cast<std::int64_t>(sizes[l + 1]) * sizes[l] + sizes[l + 1]);
  }
  std::vector<double> values(static_cast<std::size_t>(total));
  for (std::int64_t k = 0; k < K; ++k) {
    std::mt19937_64 rng(seeds[static_cast<std::size_t>(k)]);
    for (std::size_t l = 0; l + 1 < sizes.size(); ++l) {
      const std::int64_t fi = sizes[l], fo = sizes[l + 1];
      double bound = 1.0 / std::sqrt(static_cast<double>(fi));
      if (l + 2 == sizes.size()) bound *= last_scale;
      std::uniform_real_distribution<double> u(-bound, bound);
      const std::int64_t w0 = n.offset[l] + k * fo * fi, b0 = n.offset[l] + K * fo * fi + k * fo;
      for (std::int64_t i = 0; i < fo * fi; ++i) values[static_cast<std::size_t>(w0 + i)] = u(rng);
      for (std::int64_t i = 0; i < fo; ++i) values[static_cast<std::size_t>(b0 + i)] = u(rng);
    }
  }
  n.flat = torch::from_blob(values.data(), {total}, kF64).clone().set_requires_grad(true);
  return n;
}

torch::Tensor tensor_from(const std::vector<double>& v, std::int64_t rows, std::int64_t cols) {
  return torch::from_blob(const_cast<double*>(v.data()), {rows, cols}, kF64).clone();
}

std::string shape_text(const std::vector<std::uint64_t>& s) {
  std::string out = "[";
  for (std::size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  return out + "]";
}

std::string layers_text(const std::vector<int>& l) {
  std::string out = "[";
  for (std::size_t i = 0; i < l.size(); ++i) out += (i ? ", " : "") + std::to_string(l[i]);
  return out + "]";
}

}  // namespace

void set_torch_threads(int threads) { torch::set_num_threads(std::max(1, threads)); }

struct Learner::Impl {
  LearnerOptions o;
  std::mt19937_64 rng;
  Net actor;
  std::vector<Net> critics;
  std::unique_ptr<torch::optim::Adam> actor_opt, critic_opt;
  torch::Tensor actor_offset;  // [3]
  // Replay buffer (ring).
  std::vector<Transition> buffer;
  std::size_t next = 0;
  std::int64_t episodes = 0;
  std::int64_t updates = 0;
  // Normalisation (frozen at the first training call).
  bool normalized = false;
  Normalizer state_norm, goal_norm, target_norm, action_norm;
  torch::Tensor action_mean_t, action_scale_t;  // action_norm as tensors [3]

  bool param() const { return parametrized_reward(o.algorithm); }
  int target_dim() const { return param() ? kOutcomeDim : 1; }
  int critic_count() const {
    if (o.algorithm == Algorithm::kTd3) return 2;
    return param() ? o.critic_ensemble : 1;
  }
  int critic_in() const { return param() ? kStateDim + kActionDim : kStateDim + kGoalDim + kActionDim; }

  explicit Impl(const LearnerOptions& options) : o(options), rng(splitmix(options.seed)) {
    o.validate();
    actor = make_net(kStateDim + kGoalDim, o.actor_hidden, kActionDim, o.activation, {splitmix(o.seed ^ 0xA11CE)}, 3e-3);
    auto critic_seed = [&](int c) { return splitmix(o.seed ^ (0xC0FFEEull + static_cast<std::uint64_t>(c))); };
    if (o.algorithm == Algorithm::kTd3) {
      for (int c = 0; c < 2; ++c)
        critics.push_back(make_net(critic_in(), o.critic_hidden, target_dim(), o.activation, {critic_seed(c)}, 1.0));
    } else {
      // DDPG: one critic; APRG, PRG: one (batched) ensemble of critic_count() members.
      std::vector<std::uint64_t> seeds;
      for (int c = 0; c < critic_count(); ++c) seeds.push_back(critic_seed(c));
      critics.push_back(make_net(critic_in(), o.critic_hidden, target_dim(), o.activation, seeds, 1.0));
    }
    const ActionVector us = o.box.to_unit(o.safe_action);
    std::vector<double> off(3);
    for (int i = 0; i < 3; ++i) off[static_cast<std::size_t>(i)] = std::atanh(std::clamp(us(i), -0.95, 0.95));
    actor_offset = torch::from_blob(off.data(), {3}, kF64).clone();
    make_optimizers();
    state_norm.mean = Eigen::VectorXd::Zero(kStateDim);
    state_norm.scale = Eigen::VectorXd::Ones(kStateDim);
    goal_norm.mean = 0.5 * (o.goal_region.lower + o.goal_region.upper);
    goal_norm.scale = (0.5 * (o.goal_region.upper - o.goal_region.lower)).cwiseMax(0.05);
    target_norm.mean = Eigen::VectorXd::Zero(target_dim());
    target_norm.scale = Eigen::VectorXd::Ones(target_dim());
    action_norm.mean = Eigen::VectorXd::Zero(kActionDim);
    action_norm.scale = Eigen::VectorXd::Ones(kActionDim);
    sync_action_tensors();
  }

  void sync_action_tensors() {
    action_mean_t = torch::from_blob(action_norm.mean.data(), {kActionDim}, kF64).clone();
    action_scale_t = torch::from_blob(action_norm.scale.data(), {kActionDim}, kF64).clone();
  }

  void make_optimizers() {
    actor_opt = std::make_unique<torch::optim::Adam>(actor.parameters(), torch::optim::AdamOptions(o.actor_lr));
    std::vector<torch::Tensor> cp;
    for (const auto& c : critics)
      for (const auto& p : c.parameters()) cp.push_back(p);
    critic_opt = std::make_unique<torch::optim::Adam>(
        cp, torch::optim::AdamOptions(o.critic_lr).weight_decay(o.critic_weight_decay));
  }

  // The learning-rate schedule (LearnerOptions::lr_half_life), a function of the episode count
  // only, so a saved and loaded learner continues with the same rates.
  void apply_lr_schedule() {
    if (!(o.lr_half_life > 0)) return;
    const double e = static_cast<double>(std::max<std::int64_t>(0, episodes - o.warmup_episodes));
    const double f = std::max(o.lr_min_fraction, std::pow(0.5, e / o.lr_half_life));
    auto set = [](torch::optim::Adam& opt, double lr) {
      for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
    };
    set(*actor_opt, o.actor_lr * f);
    set(*critic_opt, o.critic_lr * f);
  }

  double reward_of(const Transition& t) const { return stroke_reward(t.outcome, t.goal, o.height_weight); }

  void freeze_normalization() {
    std::vector<const Transition*> use;
    for (const auto& t : buffer)
      if (!t.failed) use.push_back(&t);
    if (use.empty())
      for (const auto& t : buffer) use.push_back(&t);
    const double n = static_cast<double>(use.size());
    StateVector mean = StateVector::Zero(), var = StateVector::Zero();
    for (auto* t : use) mean += t->state;
    mean /= n;
    for (auto* t : use) var += (t->state - mean).cwiseAbs2();
    var /= n;
    StateVector floor;
    floor << 0.01, 0.01, 0.01, 0.05, 0.05, 0.05, 1.0, 1.0, 1.0;
    state_norm.mean = mean;
    state_norm.scale = var.cwiseSqrt().cwiseMax(floor);
    Eigen::VectorXd tm = Eigen::VectorXd::Zero(target_dim()), tv = Eigen::VectorXd::Zero(target_dim());
    auto target = [&](const Transition& t) {
      Eigen::VectorXd v(target_dim());
      if (param()) v = t.outcome;
      else v(0) = reward_of(t);
      return v;
    };
    for (auto* t : use) tm += target(*t);
    tm /= n;
    for (auto* t : use) tv += (target(*t) - tm).cwiseAbs2();
    tv /= n;
    target_norm.mean = tm;
    target_norm.scale = tv.cwiseSqrt().cwiseMax(0.02);
    if (o.normalize_actions) {
      Eigen::VectorXd am = Eigen::VectorXd::Zero(kActionDim), av = Eigen::VectorXd::Zero(kActionDim);
      for (auto* t : use) am += o.box.to_unit(t->action);
      am /= n;
      for (auto* t : use) av += (o.box.to_unit(t->action) - am).cwiseAbs2();
      av /= n;
      action_norm.mean = am;
      action_norm.scale = av.cwiseSqrt().cwiseMax(0.01);
      sync_action_tensors();
    }
    normalized = true;
  }

  GoalVector random_goal() {
    const GoalRegion& g = o.goal_region;
    GoalVector out;
    for (int i = 0; i < 2; ++i) {
      out(i) = g.upper(i) > g.lower(i) ? std::uniform_real_distribution<double>(g.lower(i), g.upper(i))(rng) : g.lower(i);
    }
    return out;
  }

  // One minibatch update (critic, then actor when due). Returns (critic loss, actor loss or NaN).
  std::pair<double, double> step() {
    const std::int64_t n = static_cast<std::int64_t>(buffer.size());
    const std::int64_t B = std::min<std::int64_t>(o.batch_size, n);
    std::uniform_int_distribution<std::int64_t> pick(0, n - 1);
    std::uniform_real_distribution<double> coin(0.0, 1.0);
    const int ci = critic_in();
    std::vector<double> xc(static_cast<std::size_t>(B * ci)), y(static_cast<std::size_t>(B * target_dim()));
    std::vector<double> xa(static_cast<std::size_t>(B * (kStateDim + kGoalDim))), sn(static_cast<std::size_t>(B * kStateDim));
    std::vector<double> graw(static_cast<std::size_t>(B * kGoalDim)), gn_store(static_cast<std::size_t>(B * kGoalDim));
    for (std::int64_t i = 0; i < B; ++i) {
      const Transition& t = buffer[static_cast<std::size_t>(pick(rng))];
      const Eigen::VectorXd s = state_norm.normalize(t.state);
      const Eigen::VectorXd gs = goal_norm.normalize(t.goal);
      const Eigen::VectorXd u = action_norm.normalize(o.box.to_unit(t.action));
      double* rc = &xc[static_cast<std::size_t>(i * ci)];
      int k = 0;
      for (int j = 0; j < kStateDim; ++j) rc[k++] = s(j);
      if (!param())
        for (int j = 0; j < kGoalDim; ++j) rc[k++] = gs(j);
      for (int j = 0; j < kActionDim; ++j) rc[k++] = u(j);
      Eigen::VectorXd tgt(target_dim());
      if (param()) tgt = t.outcome;
      else tgt(0) = reward_of(t);
      const Eigen::VectorXd tn = target_norm.normalize(tgt);
      for (int j = 0; j < target_dim(); ++j) y[static_cast<std::size_t>(i * target_dim() + j)] = tn(j);
      GoalVector g = t.goal;
      if (param() && o.goal_resample > 0 && coin(rng) < o.goal_resample) g = random_goal();
      const Eigen::VectorXd gn = goal_norm.normalize(g);
      for (int j = 0; j < kStateDim; ++j) {
        xa[static_cast<std::size_t>(i * (kStateDim + kGoalDim) + j)] = s(j);
        sn[static_cast<std::size_t>(i * kStateDim + j)] = s(j);
      }
      for (int j = 0; j < kGoalDim; ++j) {
        xa[static_cast<std::size_t>(i * (kStateDim + kGoalDim) + kStateDim + j)] = gn(j);
        graw[static_cast<std::size_t>(i * kGoalDim + j)] = g(j);
        gn_store[static_cast<std::size_t>(i * kGoalDim + j)] = gn(j);
      }
    }
    const torch::Tensor Xc = tensor_from(xc, B, ci);
    const torch::Tensor Y = tensor_from(y, B, target_dim());
    // Critic(s).
    critic_opt->zero_grad();
    const bool weighted = param() && (o.outcome_loss_weights.array() != 1.0).any();
    torch::Tensor W;
    if (weighted) W = torch::from_blob(const_cast<double*>(o.outcome_loss_weights.data()), {1, kOutcomeDim}, kF64).clone();
    auto critic_loss = [&](const Net& c) {
      // An ensemble's loss is the sum of its members' losses (each member's gradient is that
      // of its own mean squared error).
      if (!weighted) {
        if (c.members == 1) return torch::mse_loss(c.forward(Xc), Y);
        return torch::mse_loss(c.forward(Xc), Y.unsqueeze(0).expand({c.members, Y.size(0), Y.size(1)})) *
               static_cast<double>(c.members);
      }
      const torch::Tensor d = c.forward(Xc) - Y;
      return (d * d * W).mean() * static_cast<double>(c.members);
    };
    torch::Tensor lc = critic_loss(critics[0]);
    for (std::size_t c = 1; c < critics.size(); ++c) lc = lc + critic_loss(critics[c]);
    lc.backward();
    critic_opt->step();
    ++updates;
    double actor_loss = std::nan("");
    const bool actor_due = o.algorithm != Algorithm::kTd3 || (updates % o.policy_delay) == 0;
    if (actor_due) {
      const torch::Tensor Xa = tensor_from(xa, B, kStateDim + kGoalDim);
      const torch::Tensor Sn = tensor_from(sn, B, kStateDim);
      actor_opt->zero_grad();
      const torch::Tensor u = torch::tanh(actor.forward(Xa) + actor_offset);
      torch::Tensor la;
      if (param()) {
        const torch::Tensor G = tensor_from(graw, B, kGoalDim);
        const torch::Tensor mean = torch::from_blob(target_norm.mean.data(), {kOutcomeDim}, kF64).clone();
        const torch::Tensor scale = torch::from_blob(target_norm.scale.data(), {kOutcomeDim}, kF64).clone();
        const torch::Tensor xq = torch::cat({Sn, (u - action_mean_t) / action_scale_t}, 1);
        torch::Tensor qn = critics[0].forward(xq);
        if (critics[0].members > 1) qn = qn.mean(0);  // the ensemble's mean prediction
        const torch::Tensor q = qn * scale + mean;
        const torch::Tensor d = G - q.slice(1, 0, 2);
        const torch::Tensor dist = torch::sqrt((d * d).sum(1) + kGoalDistanceEpsilon);
        la = (dist + o.height_weight * q.select(1, 2)).mean();
      } else {
        const torch::Tensor Gn = tensor_from(gn_store, B, kGoalDim);
        la = -critics[0].forward(torch::cat({Sn, Gn, (u - action_mean_t) / action_scale_t}, 1)).mean();
      }
      la.backward();
      actor_opt->step();
      actor_loss = la.item<double>();
    }
    return {lc.item<double>(), actor_loss};
  }

  std::shared_ptr<const PolicySnapshot> snapshot() const {
    auto s = std::make_shared<PolicySnapshot>();
    s->algorithm = o.algorithm;
    s->box = o.box;
    s->height_weight = o.height_weight;
    s->post_opt_steps = o.algorithm == Algorithm::kAprg ? o.post_opt_steps : 0;
    s->post_opt_step = o.post_opt_step;
    s->state_norm = state_norm;
    s->goal_norm = goal_norm;
    s->target_norm = target_norm;
    s->action_norm = action_norm;
    const auto off = actor_offset.contiguous();
    for (int i = 0; i < 3; ++i) s->actor_offset(i) = off.data_ptr<double>()[i];
    s->actor = actor.to_mlp();
    for (const auto& c : critics)
      for (std::int64_t k = 0; k < c.members; ++k) s->critics.push_back(c.to_mlp(k));
    s->updates = updates;
    s->episodes = episodes;
    return s;
  }
};

Learner::Learner(const LearnerOptions& options) : impl_(std::make_unique<Impl>(options)) {}
Learner::~Learner() = default;

const LearnerOptions& Learner::options() const { return impl_->o; }
std::int64_t Learner::episodes() const { return impl_->episodes; }
std::size_t Learner::buffer_size() const { return impl_->buffer.size(); }
bool Learner::warmed_up() const { return impl_->episodes >= impl_->o.warmup_episodes; }
std::int64_t Learner::updates() const { return impl_->updates; }

void Learner::add(const Transition& t_in) {
  Transition t = t_in;
  if (!t.state.allFinite() || !t.goal.allFinite() || !t.action.allFinite())
    throw std::invalid_argument("learner: transition with non-finite state, goal or action");
  if (t.failed) t.outcome = failure_outcome(t.state);
  if (!t.outcome.allFinite()) throw std::invalid_argument("learner: transition with a non-finite outcome");
  t.action = impl_->o.box.clamp(t.action);
  auto& b = impl_->buffer;
  const std::size_t cap = static_cast<std::size_t>(impl_->o.buffer_capacity);
  if (b.size() < cap) {
    b.push_back(t);
  } else {
    b[impl_->next] = t;
  }
  impl_->next = (impl_->next + 1) % cap;
  ++impl_->episodes;
}

TrainStats Learner::train() { return train(impl_->o.train_steps); }

TrainStats Learner::train(int steps) {
  TrainStats st;
  if (!warmed_up() || impl_->buffer.empty() || steps <= 0) return st;
  const auto t0 = std::chrono::steady_clock::now();
  if (!impl_->normalized) impl_->freeze_normalization();
  impl_->apply_lr_schedule();
  double lc = 0, la = 0;
  int na = 0;
  for (int i = 0; i < steps; ++i) {
    const auto [c, a] = impl_->step();
    lc += c;
    if (std::isfinite(a)) {
      la += a;
      ++na;
    }
  }
  st.steps = steps;
  st.critic_loss = lc / steps;
  st.actor_loss = na ? la / na : 0.0;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return st;
}

std::shared_ptr<const PolicySnapshot> Learner::snapshot() const { return impl_->snapshot(); }

PolicyArchive Learner::to_archive() const {
  const Impl& m = *impl_;
  PolicyArchive a;
  a.add_text("options", options_to_json(m.o));
  json meta;
  meta["episodes"] = m.episodes;
  meta["updates"] = m.updates;
  meta["next"] = m.next;
  meta["normalized"] = m.normalized;
  std::ostringstream rs;
  rs << m.rng;
  meta["rng"] = rs.str();
  meta["format"] = "topspin stroke policy";
  a.add_text("meta", meta.dump());
  auto add_vec = [&](const std::string& name, const Eigen::VectorXd& v) {
    a.add_reals(name, {static_cast<std::uint64_t>(v.size())}, std::vector<double>(v.data(), v.data() + v.size()));
  };
  add_vec("norm/state_mean", m.state_norm.mean);
  add_vec("norm/state_scale", m.state_norm.scale);
  add_vec("norm/goal_mean", m.goal_norm.mean);
  add_vec("norm/goal_scale", m.goal_norm.scale);
  add_vec("norm/target_mean", m.target_norm.mean);
  add_vec("norm/target_scale", m.target_norm.scale);
  add_vec("norm/action_mean", m.action_norm.mean);
  add_vec("norm/action_scale", m.action_norm.scale);
  auto add_tensor = [&](const std::string& name, const torch::Tensor& t) {
    const auto c = t.detach().contiguous();
    std::vector<std::uint64_t> shape;
    for (auto d : c.sizes()) shape.push_back(static_cast<std::uint64_t>(d));
    a.add_reals(name, shape, std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel()));
  };
  add_tensor("net/actor_offset", m.actor_offset);
  auto add_net = [&](const std::string& prefix, const Net& n, std::int64_t k) {
    for (std::size_t l = 0; l < n.layers(); ++l) {
      add_tensor(prefix + "/w" + std::to_string(l), n.member_weight(l, k));
      add_tensor(prefix + "/b" + std::to_string(l), n.member_bias(l, k));
    }
  };
  add_net("net/actor", m.actor, 0);
  // One record set per critic (ensemble members numbered on).
  std::size_t ci = 0;
  for (const auto& c : m.critics)
    for (std::int64_t k = 0; k < c.members; ++k) add_net("net/critic" + std::to_string(ci++), c, k);
  auto add_adam = [&](const std::string& prefix, torch::optim::Adam& opt) {
    const auto& params = opt.param_groups().at(0).params();
    std::vector<std::int64_t> steps;
    for (std::size_t k = 0; k < params.size(); ++k) {
      auto it = opt.state().find(c10::guts::to_string(params[k].unsafeGetTensorImpl()));
      if (it == opt.state().end()) {
        steps.push_back(0);
        continue;
      }
      auto& st = static_cast<torch::optim::AdamParamState&>(*it->second);
      steps.push_back(st.step());
      add_tensor(prefix + "/m" + std::to_string(k), st.exp_avg());
      add_tensor(prefix + "/v" + std::to_string(k), st.exp_avg_sq());
    }
    a.add_ints(prefix + "/steps", {steps.size()}, steps);
  };
  add_adam("adam/actor", *m.actor_opt);
  add_adam("adam/critic", *m.critic_opt);
  const std::size_t n = m.buffer.size();
  std::vector<double> s, g, act, q;
  std::vector<std::int64_t> failed;
  for (const auto& t : m.buffer) {
    s.insert(s.end(), t.state.data(), t.state.data() + kStateDim);
    g.insert(g.end(), t.goal.data(), t.goal.data() + kGoalDim);
    act.insert(act.end(), t.action.data(), t.action.data() + kActionDim);
    q.insert(q.end(), t.outcome.data(), t.outcome.data() + kOutcomeDim);
    failed.push_back(t.failed ? 1 : 0);
  }
  a.add_reals("buffer/state", {n, kStateDim}, s);
  a.add_reals("buffer/goal", {n, kGoalDim}, g);
  a.add_reals("buffer/action", {n, kActionDim}, act);
  a.add_reals("buffer/outcome", {n, kOutcomeDim}, q);
  a.add_ints("buffer/failed", {n}, failed);
  return a;
}

void Learner::save(const std::string& path) const { write_file_bytes_atomic(path, to_archive().encode()); }

std::unique_ptr<Learner> Learner::from_archive(const PolicyArchive& a, const LearnerOptions* expected,
                                               const std::string& source) {
  auto fail = [&](const std::string& why) -> PolicyRefused { return PolicyRefused("saved policy " + source + " refused: " + why); };
  LearnerOptions o;
  try {
    o = options_from_json(a.text("options"));
  } catch (const std::exception& e) {
    throw fail(e.what());
  }
  if (expected) {
    if (o.algorithm != expected->algorithm)
      throw fail("it was trained with " + to_string(o.algorithm) + ", this node runs " + to_string(expected->algorithm));
    if (o.critic_hidden != expected->critic_hidden)
      throw fail("its critic has hidden layers " + layers_text(o.critic_hidden) + ", expected " +
                 layers_text(expected->critic_hidden));
    if (o.actor_hidden != expected->actor_hidden)
      throw fail("its actor has hidden layers " + layers_text(o.actor_hidden) + ", expected " +
                 layers_text(expected->actor_hidden));
    if (parametrized_reward(o.algorithm) && o.critic_ensemble != expected->critic_ensemble)
      throw fail("its critic ensemble has " + std::to_string(o.critic_ensemble) + " members, expected " +
                 std::to_string(expected->critic_ensemble));
    if (o.activation != expected->activation)
      throw fail("its activation is " + to_string(o.activation) + ", expected " + to_string(expected->activation));
    if (!o.box.lower.isApprox(expected->box.lower, 1e-12) || !o.box.upper.isApprox(expected->box.upper, 1e-12))
      throw fail("its action box differs from this node's (the networks' action units are defined by the box)");
  }
  auto learner = std::make_unique<Learner>(o);
  Impl& m = *learner->impl_;
  try {
    const json meta = json::parse(a.text("meta"));
    auto check_shape = [&](const PolicyRecord& r, const std::vector<std::uint64_t>& want, const std::string& name) {
      if (r.shape != want) throw fail("record " + name + " has shape " + shape_text(r.shape) + ", expected " + shape_text(want));
    };
    auto load_tensor = [&](const std::string& name, torch::Tensor& t) {
      const PolicyRecord& r = a.reals(name);
      std::vector<std::uint64_t> want;
      for (auto d : t.sizes()) want.push_back(static_cast<std::uint64_t>(d));
      check_shape(r, want, name);
      torch::NoGradGuard ng;
      t.copy_(torch::from_blob(const_cast<double*>(r.reals.data()), t.sizes(), kF64));
    };
    auto load_vec = [&](const std::string& name, Eigen::VectorXd& v, int size) {
      const PolicyRecord& r = a.reals(name);
      check_shape(r, {static_cast<std::uint64_t>(size)}, name);
      v = Eigen::Map<const Eigen::VectorXd>(r.reals.data(), size);
    };
    load_tensor("net/actor_offset", m.actor_offset);
    auto load_net = [&](const std::string& prefix, Net& n, std::int64_t k) {
      for (std::size_t l = 0; l < n.layers(); ++l) {
        torch::Tensor w = n.member_weight(l, k), b = n.member_bias(l, k);  // views into n.flat
        load_tensor(prefix + "/w" + std::to_string(l), w);
        load_tensor(prefix + "/b" + std::to_string(l), b);
      }
      if (a.has(prefix + "/w" + std::to_string(n.layers())))
        throw fail(prefix + " has more layers than its options say");
    };
    load_net("net/actor", m.actor, 0);
    std::size_t ci = 0;
    for (auto& c : m.critics)
      for (std::int64_t k = 0; k < c.members; ++k) load_net("net/critic" + std::to_string(ci++), c, k);
    if (a.has("net/critic" + std::to_string(ci) + "/w0")) throw fail("it holds more critics than " + to_string(o.algorithm) + " has");
    m.make_optimizers();
    auto load_adam = [&](const std::string& prefix, torch::optim::Adam& opt) {
      const auto& params = opt.param_groups().at(0).params();
      const PolicyRecord& steps = a.ints(prefix + "/steps");
      check_shape(steps, {params.size()}, prefix + "/steps");
      for (std::size_t k = 0; k < params.size(); ++k) {
        const std::int64_t st = steps.ints[k];
        if (st < 0) throw fail(prefix + "/steps holds a negative step count");
        if (st == 0) continue;
        auto state = std::make_unique<torch::optim::AdamParamState>();
        state->step(st);
        torch::Tensor mt = torch::zeros_like(params[k].detach());
        torch::Tensor vt = torch::zeros_like(params[k].detach());
        load_tensor(prefix + "/m" + std::to_string(k), mt);
        load_tensor(prefix + "/v" + std::to_string(k), vt);
        if ((vt < 0).any().item<bool>()) throw fail(prefix + "/v" + std::to_string(k) + " holds negative second moments");
        state->exp_avg(mt);
        state->exp_avg_sq(vt);
        opt.state()[c10::guts::to_string(params[k].unsafeGetTensorImpl())] = std::move(state);
      }
    };
    load_adam("adam/actor", *m.actor_opt);
    load_adam("adam/critic", *m.critic_opt);
    load_vec("norm/state_mean", m.state_norm.mean, kStateDim);
    load_vec("norm/state_scale", m.state_norm.scale, kStateDim);
    load_vec("norm/goal_mean", m.goal_norm.mean, kGoalDim);
    load_vec("norm/goal_scale", m.goal_norm.scale, kGoalDim);
    load_vec("norm/target_mean", m.target_norm.mean, m.target_dim());
    load_vec("norm/target_scale", m.target_norm.scale, m.target_dim());
    // Files written before the action normalisation existed have no action records: their
    // critics saw box units (the identity).
    if (a.has("norm/action_mean") || a.has("norm/action_scale")) {
      load_vec("norm/action_mean", m.action_norm.mean, kActionDim);
      load_vec("norm/action_scale", m.action_norm.scale, kActionDim);
    }
    m.sync_action_tensors();
    if ((m.state_norm.scale.array() <= 0).any() || (m.goal_norm.scale.array() <= 0).any() ||
        (m.target_norm.scale.array() <= 0).any() || (m.action_norm.scale.array() <= 0).any() ||
        !m.action_norm.mean.allFinite() || !m.action_norm.scale.allFinite())
      throw fail("a normalisation scale is not positive");
    const PolicyRecord& bs = a.reals("buffer/state");
    if (bs.shape.size() != 2) throw fail("buffer/state must be a matrix");
    const std::uint64_t n = bs.shape[0];
    if (n > static_cast<std::uint64_t>(o.buffer_capacity)) throw fail("the buffer holds more transitions than its capacity");
    check_shape(bs, {n, kStateDim}, "buffer/state");
    const PolicyRecord& bg = a.reals("buffer/goal");
    check_shape(bg, {n, kGoalDim}, "buffer/goal");
    const PolicyRecord& ba = a.reals("buffer/action");
    check_shape(ba, {n, kActionDim}, "buffer/action");
    const PolicyRecord& bq = a.reals("buffer/outcome");
    check_shape(bq, {n, kOutcomeDim}, "buffer/outcome");
    const PolicyRecord& bf = a.ints("buffer/failed");
    check_shape(bf, {n}, "buffer/failed");
    m.buffer.clear();
    for (std::uint64_t i = 0; i < n; ++i) {
      Transition t;
      t.state = Eigen::Map<const StateVector>(&bs.reals[i * kStateDim]);
      t.goal = Eigen::Map<const GoalVector>(&bg.reals[i * kGoalDim]);
      t.action = Eigen::Map<const ActionVector>(&ba.reals[i * kActionDim]);
      t.outcome = Eigen::Map<const OutcomeVector>(&bq.reals[i * kOutcomeDim]);
      if (bf.ints[i] != 0 && bf.ints[i] != 1) throw fail("buffer/failed holds values other than 0 and 1");
      t.failed = bf.ints[i] == 1;
      m.buffer.push_back(t);
    }
    m.episodes = meta.at("episodes").get<std::int64_t>();
    m.updates = meta.at("updates").get<std::int64_t>();
    m.next = meta.at("next").get<std::size_t>();
    m.normalized = meta.at("normalized").get<bool>();
    if (m.episodes < static_cast<std::int64_t>(n) || m.updates < 0 ||
        m.next >= static_cast<std::size_t>(o.buffer_capacity))
      throw fail("its counters do not fit its buffer");
    std::istringstream rs(meta.at("rng").get<std::string>());
    rs >> m.rng;
    if (!rs) throw fail("its generator state is malformed");
  } catch (const PolicyRefused&) {
    throw;  // already says which file and why
  } catch (const std::runtime_error& e) {
    throw fail(e.what());
  } catch (const std::exception& e) {
    throw fail(std::string("malformed metadata: ") + e.what());
  }
  return learner;
}

std::unique_ptr<Learner> Learner::load(const std::string& path, const LearnerOptions* expected) {
  std::vector<std::uint8_t> bytes;
  try {
    bytes = read_file_bytes(path);
  } catch (const std::exception& e) {
    throw std::runtime_error("saved policy " + path + " refused: " + e.what());
  }
  auto d = PolicyArchive::decode(bytes.data(), bytes.size(), path);
  if (!d.archive) throw std::runtime_error("saved policy refused: " + d.error);
  return from_archive(*d.archive, expected, path);
}

}  // namespace topspin::policy
