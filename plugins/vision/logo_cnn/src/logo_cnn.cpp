// The logo CNN's network, loss, model file and inference (logo_cnn.h). One of the two
// translation units of topspin_logo_cnn_lib that include libtorch (the other trains).
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <numbers>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "logo_cnn_internal.h"
#include "topspin/domain/ball_logo.h"

namespace topspin::logo_cnn {
namespace {

using nlohmann::json;

constexpr const char* kKind = "topspin.LogoCnn";
constexpr const char* kFormatKey = "topspin_logo_cnn/format";
constexpr const char* kConfigKey = "topspin_logo_cnn/config";
constexpr const char* kTrainingKey = "topspin_logo_cnn/training";
constexpr const char* kNetKey = "net";

// libtorch's messages carry a C++ backtrace after the first line; people need the first line.
std::string first_line(const std::string& s) {
  const auto nl = s.find('\n');
  return nl == std::string::npos ? s : s.substr(0, nl);
}

std::string shape_text(at::IntArrayRef sizes) {
  std::string s = "[";
  for (std::size_t i = 0; i < sizes.size(); ++i) s += (i ? ", " : "") + std::to_string(sizes[i]);
  return s + "]";
}

double degrees(double rad) { return rad * 180.0 / std::numbers::pi; }

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// Every parameter and buffer (batch-norm statistics) of the network by its dotted name.
std::vector<std::pair<std::string, torch::Tensor>> named_state(const LogoNet& net) {
  std::vector<std::pair<std::string, torch::Tensor>> out;
  for (const auto& p : net->named_parameters(true)) out.emplace_back(p.key(), p.value());
  for (const auto& b : net->named_buffers(true)) out.emplace_back(b.key(), b.value());
  return out;
}

torch::Tensor forward_eval(const LogoCnn::Impl& m, const std::vector<cv::Mat>& crops) {
  c10::InferenceMode guard;
  torch::Tensor x = to_input(crops, m.config.input_size);
  // libtorch convolves a batch of one small image on its native im2col path, which costs
  // several times what oneDNN's path costs; oneDNN is chosen from two images on. A lone crop
  // therefore goes through as a batch of two copies (the answer is the same, the time far less).
  if (x.size(0) == 1) return m.net.ptr()->forward(torch::cat({x, x}, 0)).narrow(0, 0, 1);
  return m.net.ptr()->forward(x);
}

}  // namespace

// ---- names --------------------------------------------------------------------------------

const char* to_string(RotationOutput r) { return r == RotationOutput::kQuaternion ? "quaternion" : "axis_angle"; }
RotationOutput rotation_output_from_string(const std::string& s) {
  if (s == "quaternion") return RotationOutput::kQuaternion;
  if (s == "axis_angle") return RotationOutput::kAxisAngle;
  throw std::invalid_argument("rotation must be quaternion or axis_angle, got '" + s + "'");
}
int pose_outputs(RotationOutput) { return 4; }

const char* to_string(LossNorm n) { return n == LossNorm::kAbsolute ? "absolute" : "squared"; }
LossNorm loss_norm_from_string(const std::string& s) {
  if (s == "absolute") return LossNorm::kAbsolute;
  if (s == "squared") return LossNorm::kSquared;
  throw std::invalid_argument("loss must be absolute or squared, got '" + s + "'");
}

// ---- configs ------------------------------------------------------------------------------

std::string NetworkConfig::validate() const {
  if (input_size < 16 || input_size > 512) return "input_size must be in [16, 512]";
  if (base_width < 1 || base_width > 256) return "base_width must be in [1, 256]";
  if (stages < 1 || stages > 6) return "stages must be in [1, 6]";
  if (blocks_per_stage < 1 || blocks_per_stage > 8) return "blocks_per_stage must be in [1, 8]";
  if (stem_stride < 1 || stem_stride > 2) return "stem_stride must be 1 or 2";
  if (fc_width < 1 || fc_width > 4096) return "fc_width must be in [1, 4096]";
  if (!(dropout >= 0 && dropout <= 0.95)) return "dropout must be in [0, 0.95]";
  if (static_cast<double>(base_width) * (1 << (stages - 1)) > 4096) return "base_width * 2^(stages-1) must be <= 4096";
  return {};
}

std::string NetworkConfig::to_json() const {
  const json j = {{"kind", kKind},
                  {"input_size", input_size},
                  {"base_width", base_width},
                  {"stages", stages},
                  {"blocks_per_stage", blocks_per_stage},
                  {"stem_stride", stem_stride},
                  {"fc_width", fc_width},
                  {"dropout", dropout},
                  {"rotation", logo_cnn::to_string(rotation)},
                  {"coordinate_channels", coordinate_channels}};
  return j.dump();
}

NetworkConfig NetworkConfig::from_json(const std::string& text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string("architecture is not JSON: ") + e.what());
  }
  if (!j.is_object()) throw std::invalid_argument("architecture is not a JSON object");
  if (!j.contains("kind") || j["kind"] != kKind)
    throw std::invalid_argument(std::string("architecture kind is not ") + kKind);
  static const std::set<std::string> known = {"kind",        "input_size", "base_width", "stages", "blocks_per_stage",
                                              "stem_stride", "fc_width",   "dropout",    "rotation",
                                              "coordinate_channels"};
  for (const auto& [k, v] : j.items())
    if (!known.count(k)) throw std::invalid_argument("architecture field '" + k + "' is unknown to this build");
  NetworkConfig c;
  auto get_int = [&](const char* key, int& out) {
    if (!j.contains(key) || !j[key].is_number_integer()) throw std::invalid_argument(std::string("architecture field '") + key + "' missing or not an integer");
    out = j[key].get<int>();
  };
  get_int("input_size", c.input_size);
  get_int("base_width", c.base_width);
  get_int("stages", c.stages);
  get_int("blocks_per_stage", c.blocks_per_stage);
  get_int("stem_stride", c.stem_stride);
  get_int("fc_width", c.fc_width);
  if (!j.contains("dropout") || !j["dropout"].is_number()) throw std::invalid_argument("architecture field 'dropout' missing or not a number");
  c.dropout = j["dropout"].get<double>();
  if (!j.contains("rotation") || !j["rotation"].is_string()) throw std::invalid_argument("architecture field 'rotation' missing or not a string");
  c.rotation = rotation_output_from_string(j["rotation"].get<std::string>());
  if (!j.contains("coordinate_channels") || !j["coordinate_channels"].is_boolean())
    throw std::invalid_argument("architecture field 'coordinate_channels' missing or not a boolean");
  c.coordinate_channels = j["coordinate_channels"].get<bool>();
  if (const std::string bad = c.validate(); !bad.empty()) throw std::invalid_argument("architecture: " + bad);
  return c;
}

std::vector<std::string> NetworkConfig::differences(const NetworkConfig& o) const {
  std::vector<std::string> d;
  auto cmp = [&](const char* name, auto a, auto b) {
    if (a != b) {
      std::ostringstream s;
      s << name << ": " << a << " vs " << b;
      d.push_back(s.str());
    }
  };
  cmp("input_size", input_size, o.input_size);
  cmp("base_width", base_width, o.base_width);
  cmp("stages", stages, o.stages);
  cmp("blocks_per_stage", blocks_per_stage, o.blocks_per_stage);
  cmp("stem_stride", stem_stride, o.stem_stride);
  cmp("fc_width", fc_width, o.fc_width);
  cmp("rotation", std::string(logo_cnn::to_string(rotation)), std::string(logo_cnn::to_string(o.rotation)));
  cmp("coordinate_channels", coordinate_channels, o.coordinate_channels);
  // Dropout does not change the weights' shapes or the inference, so it is no difference.
  return d;
}

double NetworkConfig::multiply_adds() const {
  auto down = [](int r, int stride) { return stride == 1 ? r : (r + 1) / 2; };
  int r = down(input_size, stem_stride);
  double macs = static_cast<double>(r) * r * base_width * (coordinate_channels ? 5 : 3) * 9;
  int in = base_width;
  for (int s = 0; s < stages; ++s) {
    const int out = base_width << s;
    for (int b = 0; b < blocks_per_stage; ++b) {
      const int stride = (b == 0 && s > 0) ? 2 : 1;
      r = down(r, stride);
      const double px = static_cast<double>(r) * r;
      macs += px * out * in * 9 + px * out * out * 9;
      if (stride != 1 || in != out) macs += px * out * in;
      in = out;
    }
  }
  macs += static_cast<double>(in) * fc_width + static_cast<double>(fc_width) * fc_width +
          static_cast<double>(fc_width) * (1 + pose_outputs(rotation));
  return macs;
}

std::string TrainingConfig::validate() const {
  if (epochs < 1 || epochs > 100000) return "epochs must be in [1, 100000]";
  if (batch < 2 || batch > 65536) return "batch must be in [2, 65536]";
  if (optimizer != "adam" && optimizer != "sgd") return "optimizer must be adam or sgd";
  if (!(learning_rate > 0 && learning_rate < 10)) return "learning rate must be in (0, 10)";
  if (!(final_lr_fraction > 0 && final_lr_fraction <= 1)) return "final_lr_fraction must be in (0, 1]";
  if (!(weight_decay >= 0 && weight_decay < 1)) return "weight_decay must be in [0, 1)";
  if (!(validation_fraction >= 0 && validation_fraction < 1)) return "validation_fraction must be in [0, 1)";
  if (!(noise_fraction >= 0 && noise_fraction <= 1)) return "noise_fraction must be in [0, 1]";
  if (validate_every < 1) return "validate_every must be >= 1";
  return {};
}

std::string TrainingConfig::to_json() const {
  const json j = {{"epochs", epochs},
                  {"batch", batch},
                  {"optimizer", optimizer},
                  {"learning_rate", learning_rate},
                  {"final_lr_fraction", final_lr_fraction},
                  {"weight_decay", weight_decay},
                  {"loss", logo_cnn::to_string(loss)},
                  {"normalize_pose", normalize_pose},
                  {"validation_fraction", validation_fraction},
                  {"quarter_turns", quarter_turns},
                  {"noise_fraction", noise_fraction},
                  {"seed", seed},
                  {"validate_every", validate_every}};
  return j.dump();
}

std::string Metrics::to_json() const {
  const json j = {{"crops", crops},
                  {"loss", loss},
                  {"accuracy", accuracy},
                  {"scored", scored},
                  {"mean_vector_angle_deg", mean_vector_angle_deg},
                  {"median_vector_angle_deg", median_vector_angle_deg},
                  {"mean_geodesic_deg", mean_geodesic_deg},
                  {"median_geodesic_deg", median_geodesic_deg}};
  return j.dump();
}

// ---- network ------------------------------------------------------------------------------

BasicBlockImpl::BasicBlockImpl(int in, int out, int stride) {
  namespace nn = torch::nn;
  conv1 = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(in, out, 3).stride(stride).padding(1).bias(false)));
  bn1 = register_module("bn1", nn::BatchNorm2d(out));
  conv2 = register_module("conv2", nn::Conv2d(nn::Conv2dOptions(out, out, 3).stride(1).padding(1).bias(false)));
  bn2 = register_module("bn2", nn::BatchNorm2d(out));
  if (stride != 1 || in != out) {
    shortcut_conv = register_module("shortcut_conv", nn::Conv2d(nn::Conv2dOptions(in, out, 1).stride(stride).bias(false)));
    shortcut_bn = register_module("shortcut_bn", nn::BatchNorm2d(out));
  }
}

torch::Tensor BasicBlockImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = torch::relu(bn1(conv1(x)));
  y = bn2(conv2(y));
  return torch::relu(y + (shortcut_conv ? shortcut_bn(shortcut_conv(x)) : x));
}

LogoNetImpl::LogoNetImpl(const NetworkConfig& c) : config(c) {
  namespace nn = torch::nn;
  const int in_channels = c.coordinate_channels ? 5 : 3;
  stem = register_module("stem",
                         nn::Conv2d(nn::Conv2dOptions(in_channels, c.base_width, 3).stride(c.stem_stride).padding(1).bias(false)));
  stem_bn = register_module("stem_bn", nn::BatchNorm2d(c.base_width));
  blocks = register_module("blocks", nn::Sequential());
  int in = c.base_width;
  for (int s = 0; s < c.stages; ++s) {
    const int out = c.base_width << s;
    for (int b = 0; b < c.blocks_per_stage; ++b) {
      blocks->push_back(BasicBlock(in, out, (b == 0 && s > 0) ? 2 : 1));
      in = out;
    }
  }
  fc1 = register_module("fc1", nn::Linear(in, c.fc_width));
  fc2 = register_module("fc2", nn::Linear(c.fc_width, c.fc_width));
  head = register_module("head", nn::Linear(c.fc_width, 1 + pose_outputs(c.rotation)));
  dropout = register_module("dropout", nn::Dropout(c.dropout));
  // He initialisation of the convolutions (the ResNet paper's), batch norm at identity; the last
  // batch norm of each residual branch starts at zero so every block starts as the identity
  // (Goyal et al. 2017): deep stacks train from the first step.
  for (auto& m : modules(false)) {
    if (auto* conv = m->as<nn::Conv2d>()) nn::init::kaiming_normal_(conv->weight, 0.0, torch::kFanOut, torch::kReLU);
  }
  for (auto& child : blocks->children()) {
    if (auto* block = child->as<BasicBlock>()) nn::init::zeros_(block->bn2->weight);
  }
}

torch::Tensor LogoNetImpl::forward(const torch::Tensor& x) {
  torch::Tensor in = x;
  if (config.coordinate_channels) {
    // Channel 3: x (columns) from -1 to 1; channel 4: y (rows).
    const std::int64_t b = x.size(0), h = x.size(2), w = x.size(3);
    const torch::Tensor xs = torch::linspace(-1.0, 1.0, w, x.options()).view({1, 1, 1, w}).expand({b, 1, h, w});
    const torch::Tensor ys = torch::linspace(-1.0, 1.0, h, x.options()).view({1, 1, h, 1}).expand({b, 1, h, w});
    in = torch::cat({x, xs, ys}, 1);
  }
  torch::Tensor h = torch::relu(stem_bn(stem(in)));
  h = blocks->forward(h);
  h = torch::adaptive_avg_pool2d(h, {1, 1}).flatten(1);
  h = dropout(torch::relu(fc1(h)));
  h = dropout(torch::relu(fc2(h)));
  h = head(h);
  return torch::cat({torch::tanh(h.narrow(1, 0, 1)), h.narrow(1, 1, h.size(1) - 1)}, 1);
}

torch::Tensor to_input(const std::vector<cv::Mat>& crops, int size) {
  const auto n = static_cast<std::int64_t>(crops.size());
  torch::Tensor x = torch::empty({n, 3, size, size}, torch::kFloat32);
  float* dst = x.data_ptr<float>();
  const std::size_t plane = static_cast<std::size_t>(size) * size;
  for (std::int64_t i = 0; i < n; ++i) {
    const cv::Mat& c = crops[static_cast<std::size_t>(i)];
    if (c.type() != CV_8UC3 || c.rows != size || c.cols != size) {
      throw std::invalid_argument("crop " + std::to_string(i) + " is " + std::to_string(c.cols) + "x" + std::to_string(c.rows) +
                                  " of OpenCV type " + std::to_string(c.type()) + "; the network takes " +
                                  std::to_string(size) + "x" + std::to_string(size) + " CV_8UC3 (BGR)");
    }
    float* b = dst + static_cast<std::size_t>(i) * 3 * plane;
    for (int y = 0; y < size; ++y) {
      const std::uint8_t* row = c.ptr<std::uint8_t>(y);
      for (int xx = 0; xx < size; ++xx) {
        const std::size_t o = static_cast<std::size_t>(y) * size + xx;
        for (int ch = 0; ch < 3; ++ch) b[ch * plane + o] = (static_cast<float>(row[3 * xx + ch]) - kInputOffset) * kInputScale;
      }
    }
  }
  return x;
}

torch::Tensor conditional_loss_rows(const torch::Tensor& outputs, const torch::Tensor& targets, LossNorm norm,
                                    bool normalize_pose, RotationOutput rotation) {
  const std::int64_t n = outputs.size(1) - 1;
  const torch::Tensor ov = outputs.select(1, 0), tv = targets.select(1, 0);
  const torch::Tensor condition = (tv + 1.0) * 0.5;  // t_v in {-1, 1} -> {0, 1}
  torch::Tensor op = outputs.narrow(1, 1, n);
  const torch::Tensor tp = targets.narrow(1, 1, n);
  if (normalize_pose) {
    // The small floor keeps the gradient finite for an output at zero.
    if (rotation == RotationOutput::kQuaternion) {
      op = op / op.norm(2, 1, true).clamp_min(1e-6);
    } else {
      const torch::Tensor axis = op.narrow(1, 0, 3);
      op = torch::cat({axis / axis.norm(2, 1, true).clamp_min(1e-6), op.narrow(1, 3, n - 3)}, 1);
    }
  }
  auto norm_of = [norm](const torch::Tensor& t) { return norm == LossNorm::kAbsolute ? t.abs() : t.square(); };
  const torch::Tensor classification = norm_of(ov - tv);
  // q and -q (axis, angle and -axis, -angle) are one rotation: the nearer sign counts.
  const torch::Tensor pose = torch::minimum(norm_of(op - tp).sum(1), norm_of(op + tp).sum(1));
  return classification + condition * pose;
}

std::vector<LogoPrediction> predictions_from(const torch::Tensor& outputs, RotationOutput r) {
  const torch::Tensor o = outputs.to(torch::kFloat32).contiguous();
  const std::int64_t rows = o.size(0), cols = o.size(1);
  const float* p = o.data_ptr<float>();
  std::vector<LogoPrediction> out(static_cast<std::size_t>(rows));
  for (std::int64_t i = 0; i < rows; ++i) {
    const float* row = p + i * cols;
    LogoPrediction& pr = out[static_cast<std::size_t>(i)];
    bool finite = std::isfinite(row[0]);
    pr.visibility = finite ? std::clamp(static_cast<double>(row[0]), -1.0, 1.0) : -1.0;
    bool pose_ok = true;
    pr.view_from_ball = pose_from_outputs(row + 1, r, &pose_ok);
    pr.logo_view = pr.view_from_ball * Eigen::Vector3d::UnitZ();
    pr.finite = finite && pose_ok;
  }
  return out;
}

// ---- pose representation -------------------------------------------------------------------

std::vector<float> pose_target(const Eigen::Quaterniond& view_from_ball, RotationOutput r) {
  Eigen::Quaterniond q = view_from_ball.normalized();
  if (r == RotationOutput::kQuaternion)
    return {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // angle in [0, pi]
  const double s = q.vec().norm();
  const double angle = 2.0 * std::atan2(s, q.w());
  const Eigen::Vector3d axis = s > 1e-12 ? Eigen::Vector3d(q.vec() / s) : Eigen::Vector3d::UnitZ();
  return {static_cast<float>(axis.x()), static_cast<float>(axis.y()), static_cast<float>(axis.z()), static_cast<float>(angle)};
}

Eigen::Quaterniond pose_from_outputs(const float* pose, RotationOutput r, bool* finite) {
  bool ok = std::isfinite(pose[0]) && std::isfinite(pose[1]) && std::isfinite(pose[2]) && std::isfinite(pose[3]);
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  if (ok && r == RotationOutput::kQuaternion) {
    const Eigen::Vector4d v(pose[0], pose[1], pose[2], pose[3]);
    if (v.norm() > 1e-6) q = Eigen::Quaterniond(v[0], v[1], v[2], v[3]).normalized();
    else ok = false;
  } else if (ok) {
    const Eigen::Vector3d axis(pose[0], pose[1], pose[2]);
    if (axis.norm() > 1e-6) q = Eigen::Quaterniond(Eigen::AngleAxisd(pose[3], axis.normalized())).normalized();
    else ok = false;
  }
  if (finite) *finite = ok;
  return q;
}

double conditional_loss(const std::vector<std::vector<float>>& outputs, const std::vector<std::vector<float>>& targets,
                        LossNorm norm, bool normalize_pose, RotationOutput rotation) {
  if (outputs.size() != targets.size() || outputs.empty())
    throw std::invalid_argument("conditional_loss: outputs and targets must be non-empty and of one length");
  const std::size_t cols = outputs.front().size();
  if (cols < 2) throw std::invalid_argument("conditional_loss: rows need a visibility and a pose");
  torch::Tensor o = torch::empty({static_cast<std::int64_t>(outputs.size()), static_cast<std::int64_t>(cols)});
  torch::Tensor t = torch::empty_like(o);
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    if (outputs[i].size() != cols || targets[i].size() != cols)
      throw std::invalid_argument("conditional_loss: row " + std::to_string(i) + " has another length");
    for (std::size_t k = 0; k < cols; ++k) {
      o[static_cast<std::int64_t>(i)][static_cast<std::int64_t>(k)] = outputs[i][k];
      t[static_cast<std::int64_t>(i)][static_cast<std::int64_t>(k)] = targets[i][k];
    }
  }
  if (normalize_pose && cols != static_cast<std::size_t>(1 + pose_outputs(rotation)))
    throw std::invalid_argument("conditional_loss: a normalised pose needs rows of 1 + 4 values");
  return conditional_loss_rows(o, t, norm, normalize_pose, rotation).mean().item<double>();
}

// ---- augmentation --------------------------------------------------------------------------

cv::Mat turn_crop(const cv::Mat& crop, int quarter_turns) {
  const int k = ((quarter_turns % 4) + 4) % 4;
  if (k == 0) return crop;
  cv::Mat out;
  // With y down, a clockwise turn on screen maps the offset (dx, dy) to (-dy, dx): +90 degrees
  // about the view z axis.
  cv::rotate(crop, out, k == 1 ? cv::ROTATE_90_CLOCKWISE : k == 2 ? cv::ROTATE_180 : cv::ROTATE_90_COUNTERCLOCKWISE);
  return out;
}

Eigen::Quaterniond turn_label(const Eigen::Quaterniond& view_from_ball, int quarter_turns) {
  const int k = ((quarter_turns % 4) + 4) % 4;
  return (Eigen::Quaterniond(Eigen::AngleAxisd(k * std::numbers::pi / 2, Eigen::Vector3d::UnitZ())) * view_from_ball)
      .normalized();
}

// ---- the model ----------------------------------------------------------------------------

LogoCnn::LogoCnn(const NetworkConfig& config, std::uint64_t init_seed) : impl_(std::make_unique<Impl>()) {
  if (const std::string bad = config.validate(); !bad.empty()) throw std::invalid_argument("logo CNN: " + bad);
  impl_->config = config;
  // The initial weights come from torch's process-wide generator, seeded here; its previous
  // state is put back so that making a network (or loading one, which makes one first) does not
  // change the random stream of anything else in the process that uses torch.
  at::Generator gen = at::detail::getDefaultCPUGenerator();
  at::Tensor saved;
  {
    std::lock_guard<std::mutex> lock(gen.mutex());
    saved = gen.get_state();
  }
  torch::manual_seed(init_seed);
  impl_->net = LogoNet(config);
  {
    std::lock_guard<std::mutex> lock(gen.mutex());
    gen.set_state(saved);
  }
  impl_->net->eval();
}

LogoCnn::~LogoCnn() = default;
LogoCnn::LogoCnn(LogoCnn&&) noexcept = default;
LogoCnn& LogoCnn::operator=(LogoCnn&&) noexcept = default;

const NetworkConfig& LogoCnn::config() const { return impl_->config; }
const std::string& LogoCnn::training_json() const { return impl_->training_json; }

std::int64_t LogoCnn::parameter_count() const {
  std::int64_t n = 0;
  for (const auto& p : impl_->net->parameters()) n += p.numel();
  return n;
}

void LogoCnn::save(const std::string& path, const std::string& training_json) const {
  try {
    const json parsed = json::parse(training_json);
    if (!parsed.is_object()) throw std::invalid_argument("not a JSON object");
  } catch (const std::exception& e) {
    throw ModelFileError(path + ": training record is not JSON: " + e.what());
  }
  c10::Dict<std::string, at::Tensor> state;
  for (const auto& [name, t] : named_state(impl_->net)) state.insert(name, t.detach().contiguous().clone());
  torch::serialize::OutputArchive archive;
  archive.write(kFormatKey, c10::IValue(static_cast<std::int64_t>(kModelFormatVersion)));
  archive.write(kConfigKey, c10::IValue(impl_->config.to_json()));
  archive.write(kTrainingKey, c10::IValue(training_json));
  archive.write(kNetKey, c10::IValue(state));
  // Written next to the target and renamed over it: an interrupted save leaves the old file.
  const std::string tmp = path + ".partial";
  try {
    archive.save_to(tmp);
  } catch (const std::exception& e) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw ModelFileError(path + ": cannot write: " + first_line(e.what()));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw ModelFileError(path + ": cannot write: " + ec.message());
  }
}

LogoCnn LogoCnn::load(const std::string& path, const NetworkConfig* expected) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw ModelFileError(path + ": no such model file");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const std::exception& e) {
    throw ModelFileError(path + ": not a readable libtorch archive (corrupt or truncated?): " + first_line(e.what()));
  }
  c10::IValue format, config_text, training, net_state;
  try {
    if (!archive.try_read(kFormatKey, format) || !format.isInt())
      throw ModelFileError(path + ": not a logo CNN model file (no '" + kFormatKey + "' entry)");
    if (format.toInt() != kModelFormatVersion)
      throw ModelFileError(path + ": model format version " + std::to_string(format.toInt()) + ", this build reads version " +
                           std::to_string(kModelFormatVersion));
    if (!archive.try_read(kConfigKey, config_text) || !config_text.isString())
      throw ModelFileError(path + ": no architecture entry ('" + kConfigKey + "')");
    if (!archive.try_read(kNetKey, net_state) || !net_state.isGenericDict())
      throw ModelFileError(path + ": no weights entry ('" + kNetKey + "')");
    if (archive.try_read(kTrainingKey, training) && !training.isString())
      throw ModelFileError(path + ": training entry is not text");
  } catch (const ModelFileError&) {
    throw;
  } catch (const std::exception& e) {
    throw ModelFileError(path + ": unreadable entry: " + first_line(e.what()));
  }
  NetworkConfig config;
  try {
    config = NetworkConfig::from_json(config_text.toStringRef());
  } catch (const std::exception& e) {
    throw ModelFileError(path + ": " + e.what());
  }
  if (expected) {
    const auto diff = expected->differences(config);
    if (!diff.empty()) {
      std::string s = path + ": another architecture than expected (expected vs file):";
      for (const auto& d : diff) s += " " + d + ";";
      s.pop_back();
      throw ModelFileError(s);
    }
  }
  LogoCnn model(config);
  std::map<std::string, at::Tensor> stored;
  for (const auto& e : net_state.toGenericDict()) {
    if (!e.key().isString() || !e.value().isTensor()) throw ModelFileError(path + ": weights entry holds a non-tensor");
    stored[e.key().toStringRef()] = e.value().toTensor();
  }
  torch::NoGradGuard no_grad;
  for (auto& [name, target] : named_state(model.impl_->net)) {
    const auto it = stored.find(name);
    if (it == stored.end()) throw ModelFileError(path + ": tensor '" + name + "' of the stored architecture is missing");
    const at::Tensor& t = it->second;
    if (t.sizes() != target.sizes())
      throw ModelFileError(path + ": tensor '" + name + "' has shape " + shape_text(t.sizes()) + " in the file; the stored architecture " +
                           "needs " + shape_text(target.sizes()));
    if (t.scalar_type() != target.scalar_type())
      throw ModelFileError(path + ": tensor '" + name + "' has another element type in the file");
    if (t.is_floating_point() && !torch::isfinite(t).all().item<bool>())
      throw ModelFileError(path + ": tensor '" + name + "' holds non-finite values");
    target.copy_(t);
    stored.erase(it);
  }
  if (!stored.empty())
    throw ModelFileError(path + ": tensor '" + stored.begin()->first + "' in the file is not part of the stored architecture");
  model.impl_->training_json = training.isString() ? training.toStringRef() : std::string("{}");
  model.impl_->net->eval();
  return model;
}

std::vector<std::vector<float>> LogoCnn::raw_outputs(const std::vector<cv::Mat>& crops) const {
  if (crops.empty()) return {};
  const torch::Tensor o = forward_eval(*impl_, crops).contiguous();
  std::vector<std::vector<float>> out(static_cast<std::size_t>(o.size(0)));
  const float* p = o.data_ptr<float>();
  for (std::size_t i = 0; i < out.size(); ++i) out[i].assign(p + i * o.size(1), p + (i + 1) * o.size(1));
  return out;
}

std::vector<LogoPrediction> LogoCnn::predict(const std::vector<cv::Mat>& crops) const {
  if (crops.empty()) return {};
  return predictions_from(forward_eval(*impl_, crops), impl_->config.rotation);
}

// ---- metrics ------------------------------------------------------------------------------

Metrics evaluate(const LogoCnn& model, const std::vector<LabelledCrop>& crops, int batch, double visibility_threshold,
                 LossNorm norm, bool normalize_pose) {
  Metrics m;
  m.crops = static_cast<int>(crops.size());
  if (crops.empty()) return m;
  batch = std::max(1, batch);
  const RotationOutput rot = model.config().rotation;
  double loss_sum = 0;
  int correct = 0;
  std::vector<double> vector_angles, geodesics;
  for (std::size_t first = 0; first < crops.size(); first += static_cast<std::size_t>(batch)) {
    const std::size_t last = std::min(crops.size(), first + static_cast<std::size_t>(batch));
    std::vector<cv::Mat> images;
    torch::Tensor targets = torch::empty({static_cast<std::int64_t>(last - first), 1 + pose_outputs(rot)});
    for (std::size_t i = first; i < last; ++i) {
      images.push_back(crops[i].image);
      const auto pose = pose_target(crops[i].view_from_ball, rot);
      const auto row = static_cast<std::int64_t>(i - first);
      targets[row][0] = crops[i].visible ? 1.0f : -1.0f;
      for (std::size_t k = 0; k < pose.size(); ++k) targets[row][static_cast<std::int64_t>(k + 1)] = pose[k];
    }
    torch::Tensor out = forward_eval(*LogoCnnAccess::impl(model), images);
    loss_sum += conditional_loss_rows(out, targets, norm, normalize_pose, rot).sum().item<double>();
    const auto pred = predictions_from(out, rot);
    for (std::size_t i = first; i < last; ++i) {
      const LogoPrediction& p = pred[i - first];
      const bool called_visible = p.finite && p.visibility > visibility_threshold;
      correct += called_visible == crops[i].visible;
      if (!(called_visible && crops[i].visible)) continue;
      const Eigen::Vector3d truth = crops[i].view_from_ball.normalized() * Eigen::Vector3d::UnitZ();
      vector_angles.push_back(degrees(domain::vector_angle(p.logo_view, truth)));
      geodesics.push_back(degrees(domain::geodesic_distance(p.view_from_ball, crops[i].view_from_ball)));
    }
  }
  m.loss = loss_sum / m.crops;
  m.accuracy = static_cast<double>(correct) / m.crops;
  m.scored = static_cast<int>(vector_angles.size());
  if (m.scored > 0) {
    double va = 0, gd = 0;
    for (std::size_t i = 0; i < vector_angles.size(); ++i) {
      va += vector_angles[i];
      gd += geodesics[i];
    }
    m.mean_vector_angle_deg = va / m.scored;
    m.mean_geodesic_deg = gd / m.scored;
    m.median_vector_angle_deg = median(vector_angles);
    m.median_geodesic_deg = median(geodesics);
  }
  return m;
}

void set_torch_threads(int threads) { torch::set_num_threads(std::max(1, threads)); }
int torch_threads() { return torch::get_num_threads(); }

}  // namespace topspin::logo_cnn
