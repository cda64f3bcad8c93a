// Training of the logo CNN (logo_cnn.h train(), of a new network or continuing a copy of a
// trained one, the same way): seeded split into training and validation
// crops, minibatches with the augmentation (quarter turns about the view axis with the label
// turned alike, Gaussian pixel noise), the conditional loss, Adam or SGD with a warm-up and a
// cosine decay of the learning rate, validation metrics per epoch.
//
// Determinism: every random choice (split, shuffles, turns, noise) comes from one
// std::mt19937_64 seeded with TrainingConfig::seed; the initial weights and dropout draw from
// torch's generator, seeded from it. On one torch thread the same crops and configs give the
// same model bit for bit. Training reseeds torch's process-wide generator: it is meant for the
// command line tools and tests, not for a process that runs graphs.
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <numeric>
#include <random>

#include "logo_cnn_internal.h"

namespace topspin::logo_cnn {
namespace {

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

void set_learning_rate(torch::optim::Optimizer& opt, double lr, bool adam) {
  for (auto& group : opt.param_groups()) {
    if (adam) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    else static_cast<torch::optim::SGDOptions&>(group.options()).lr(lr);
  }
}

// Both train()s: `initial` null trains a new network of `network`, else a copy of it.
TrainingResult train_from(const std::vector<LabelledCrop>& crops, const NetworkConfig& network, const LogoCnn* initial,
                          const TrainingConfig& training, const std::function<void(const EpochReport&)>& on_epoch,
                          const std::function<void(int, int)>& on_batch) {
  if (const std::string bad = network.validate(); !bad.empty()) throw std::invalid_argument("network: " + bad);
  if (const std::string bad = training.validate(); !bad.empty()) throw std::invalid_argument("training: " + bad);
  const int size = network.input_size;
  for (std::size_t i = 0; i < crops.size(); ++i) {
    const cv::Mat& m = crops[i].image;
    if (m.type() != CV_8UC3 || m.rows != size || m.cols != size)
      throw std::invalid_argument("training crop " + std::to_string(i) + " is not " + std::to_string(size) + "x" +
                                  std::to_string(size) + " CV_8UC3");
  }
  std::mt19937_64 rng(training.seed);
  std::vector<std::size_t> order(crops.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::shuffle(order.begin(), order.end(), rng);
  const auto n_val = static_cast<std::size_t>(std::llround(training.validation_fraction * static_cast<double>(crops.size())));
  if (crops.size() < n_val + 2) throw std::invalid_argument("training needs at least 2 crops besides the validation crops");
  std::vector<LabelledCrop> validation;
  for (std::size_t i = 0; i < n_val; ++i) validation.push_back(crops[order[i]]);
  std::vector<std::size_t> train_idx(order.begin() + static_cast<std::ptrdiff_t>(n_val), order.end());

  TrainingResult result{LogoCnn(network, splitmix(training.seed)), {}, static_cast<int>(train_idx.size()),
                        static_cast<int>(validation.size())};
  LogoNet& net = LogoCnnAccess::net(result.model);
  if (initial) {
    // Parameters and buffers (batch-norm statistics) by their dotted names: the same
    // architecture has the same names and shapes.
    torch::NoGradGuard no_grad;
    const LogoNet& from = LogoCnnAccess::net(*initial);
    const auto src_p = from->named_parameters(true), src_b = from->named_buffers(true);
    for (auto& p : net->named_parameters(true)) p.value().copy_(src_p[p.key()]);
    for (auto& b : net->named_buffers(true)) b.value().copy_(src_b[b.key()]);
  }
  // Dropout draws from torch's process-wide generator: seeded too, for a reproducible run.
  torch::manual_seed(splitmix(training.seed + 1));
  const bool adam = training.optimizer == "adam";
  std::unique_ptr<torch::optim::Optimizer> opt;
  if (adam) {
    opt = std::make_unique<torch::optim::Adam>(
        net->parameters(), torch::optim::AdamOptions(training.learning_rate).weight_decay(training.weight_decay));
  } else {
    opt = std::make_unique<torch::optim::SGD>(
        net->parameters(),
        torch::optim::SGDOptions(training.learning_rate).momentum(0.9).nesterov(true).weight_decay(training.weight_decay));
  }

  const std::size_t batch = static_cast<std::size_t>(training.batch);
  // A last batch of one crop is dropped: batch norm cannot normalise a single sample.
  const std::size_t full = train_idx.size() / batch, rest = train_idx.size() % batch;
  const int batches_per_epoch = static_cast<int>(full + (rest >= 2 ? 1 : 0));
  const int total = batches_per_epoch * training.epochs;
  // Warm-up: the rate rises linearly over the first steps (Adam's first moments are noisy and
  // batch norm's statistics still move), then falls along half a cosine.
  const int warmup = std::max(1, std::min(200, total / 20));
  const double lr0 = training.learning_rate, lr_end = training.learning_rate * training.final_lr_fraction;
  auto rate_at = [&](int step) {
    if (step < warmup) return lr0 * (step + 1) / warmup;
    const double t = static_cast<double>(step - warmup) / std::max(1, total - warmup);
    return lr_end + 0.5 * (lr0 - lr_end) * (1.0 + std::cos(std::numbers::pi * t));
  };
  const RotationOutput rot = network.rotation;
  const int pose_n = pose_outputs(rot);
  const float noise_sd = static_cast<float>(training.noise_fraction * 255.0) * kInputScale;
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::uniform_int_distribution<int> quarter(0, 3);
  const auto t0 = std::chrono::steady_clock::now();
  int step = 0;
  for (int epoch = 1; epoch <= training.epochs; ++epoch) {
    std::shuffle(train_idx.begin(), train_idx.end(), rng);
    net->train();
    double loss_sum = 0;
    int loss_batches = 0;
    for (int b = 0; b < batches_per_epoch; ++b, ++step) {
      const std::size_t first = static_cast<std::size_t>(b) * batch;
      const std::size_t last = std::min(train_idx.size(), first + batch);
      std::vector<cv::Mat> images;
      images.reserve(last - first);
      torch::Tensor targets = torch::empty({static_cast<std::int64_t>(last - first), 1 + pose_n});
      float* tp = targets.data_ptr<float>();
      for (std::size_t i = first; i < last; ++i) {
        const LabelledCrop& c = crops[train_idx[i]];
        const int k = training.quarter_turns ? quarter(rng) : 0;
        images.push_back(turn_crop(c.image, k));
        const auto pose = pose_target(turn_label(c.view_from_ball, k), rot);
        float* row = tp + static_cast<std::size_t>(i - first) * static_cast<std::size_t>(1 + pose_n);
        row[0] = c.visible ? 1.0f : -1.0f;
        std::copy(pose.begin(), pose.end(), row + 1);
      }
      torch::Tensor x = to_input(images, size);
      if (noise_sd > 0) {
        float* px = x.data_ptr<float>();
        const std::int64_t n = x.numel();
        for (std::int64_t i = 0; i < n; ++i) px[i] += noise_sd * normal(rng);
      }
      set_learning_rate(*opt, rate_at(step), adam);
      opt->zero_grad();
      torch::Tensor loss = conditional_loss_rows(net->forward(x), targets, training.loss, training.normalize_pose, rot).mean();
      loss.backward();
      opt->step();
      const double l = loss.item<double>();
      if (!std::isfinite(l))
        throw std::runtime_error("training diverged (non-finite loss) at epoch " + std::to_string(epoch) +
                                 "; lower the learning rate");
      loss_sum += l;
      ++loss_batches;
      if (on_batch) on_batch(step + 1, total);
    }
    EpochReport r;
    r.epoch = epoch;
    r.epochs = training.epochs;
    r.learning_rate = rate_at(std::max(0, step - 1));
    r.train_loss = loss_batches ? loss_sum / loss_batches : 0.0;
    if (!validation.empty() && (epoch % training.validate_every == 0 || epoch == training.epochs)) {
      net->eval();
      r.validation = evaluate(result.model, validation, 256, 0.0, training.loss, training.normalize_pose);
      r.validated = true;
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    result.history.push_back(r);
    if (on_epoch) on_epoch(r);
  }
  net->eval();
  LogoCnnAccess::impl(result.model)->training_json = training.to_json();
  return result;
}

}  // namespace

TrainingResult train(const std::vector<LabelledCrop>& crops, const NetworkConfig& network, const TrainingConfig& training,
                     const std::function<void(const EpochReport&)>& on_epoch, const std::function<void(int, int)>& on_batch) {
  return train_from(crops, network, nullptr, training, on_epoch, on_batch);
}

TrainingResult train(const std::vector<LabelledCrop>& crops, const LogoCnn& initial, const TrainingConfig& training,
                     const std::function<void(const EpochReport&)>& on_epoch, const std::function<void(int, int)>& on_batch) {
  return train_from(crops, initial.config(), &initial, training, on_epoch, on_batch);
}

}  // namespace topspin::logo_cnn
