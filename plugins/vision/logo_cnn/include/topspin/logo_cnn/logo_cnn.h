// The logo CNN (dissertation Appendix B III, "spin estimation by CNN on ball image"): from one
// spin-camera crop of the ball, whether its printed logo faces the camera and the ball's whole
// orientation. Method 2 of docs/spin.md; the spin is then fitted to the logo positions of a pass
// exactly as for the image processing method.
//
// Consumes: crops as the BallCropper cuts them (CV_8UC3 BGR, input_size x input_size, the ball
//           centred; topspin.BallCrop's view frame: x image right, y image down, z from the
//           camera to the ball).
// Produces: per crop a visibility score in [-1, 1] (tanh; the paper labels a hidden logo -1, a
//           visible one +1), view_from_ball (the ball frame's +z is the logo centre,
//           domain/ball_logo.h) and logo_view = view_from_ball * (0, 0, 1).
//
// Network (NetworkConfig): a ResNet (He et al. 2016) of residual basic blocks — a 3x3 stem (on
// B, G, R and, by default, two pixel-coordinate channels), then `stages` stages of
// `blocks_per_stage` blocks whose width doubles and resolution halves from stage to stage —
// global average pooling, two fully connected layers of fc_width (the paper's
// best variant, Table I: GAP + FC) and one linear layer giving [visibility, pose...]. The pose
// head is a quaternion (w, x, y, z) or an axis-angle (axis x, y, z, angle); both have the sign
// ambiguity the paper's loss handles: q and -q, (axis, angle) and (-axis, -angle) are the same
// rotation. The paper's ResNet-18 (base_width 64, 2 blocks in each of 4 stages, FC 512) is far
// too slow for the CPU target; widths and depth are configurable (see the defaults).
//
// Loss (Appendix B III-D, conditional): L = |o_v - t_v| + c * min(sum |o_i - t_i|, sum |o_i + t_i|)
// with t_v in {-1, +1} the visibility label and c = (t_v + 1) / 2 in {0, 1}: the pose is learnt
// only where the logo shows (LossNorm::kAbsolute); LossNorm::kSquared is the paper's other
// variant, squares instead of absolute values (TrainingConfig::loss says which is the default).
//
// Model file (save/load): one libtorch archive (torch::serialize::OutputArchive) holding
//   "topspin_logo_cnn/format"    int, kModelFormatVersion
//   "topspin_logo_cnn/config"    string, NetworkConfig as JSON (the architecture)
//   "topspin_logo_cnn/training"  string, free JSON (how it was trained; informational)
//   "net"                        dict name -> tensor: every weight and batch-norm statistic by
//                                its dotted module path ("blocks.0.conv1.weight")
// Loading rebuilds the network from the stored config and refuses, naming the file and what
// differs, a file that is no libtorch archive (corrupt, truncated), not a logo CNN model, of
// another format version, of another architecture than the caller expects, or whose tensors do
// not fit the stored architecture.
//
// libtorch stays inside this library's .cpp files: code including this header needs no torch
// headers. Inference is CPU; it uses torch's thread pool as configured by the process (the
// command line tools set it from --threads; nodes leave it alone).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

namespace topspin::logo_cnn {

inline constexpr int kModelFormatVersion = 1;

enum class RotationOutput { kQuaternion, kAxisAngle };
const char* to_string(RotationOutput r);
// "quaternion" or "axis_angle"; throws std::invalid_argument otherwise.
RotationOutput rotation_output_from_string(const std::string& s);
// Number of pose outputs: 4 for both (quaternion w,x,y,z; axis x,y,z and angle).
int pose_outputs(RotationOutput r);

enum class LossNorm { kAbsolute, kSquared };
const char* to_string(LossNorm n);
LossNorm loss_norm_from_string(const std::string& s);

struct NetworkConfig {
  // Side of the square input crop [px]. Default 64 (BallCropperOptions::crop_size).
  int input_size = 64;
  // Channels of the stem and the first stage; stage k has base_width * 2^k. Default 16 (the
  // paper's ResNet-18 has 64): a quarter of the width is ~1/16 of the multiply-adds, what a
  // 2-core CPU affords within the per-crop time budget.
  int base_width = 16;
  // Stages of residual blocks (each after the first halves the resolution). Default 4.
  int stages = 4;
  // Residual basic blocks per stage. Default 1 (ResNet-18: 2).
  int blocks_per_stage = 1;
  // Stride of the 3x3 stem convolution: 2 gives the first stage input_size/2 (what keeps the
  // first stage affordable). Default 2.
  int stem_stride = 2;
  // Width of the two fully connected layers between the pooled features and the heads. Default
  // 128 (the paper: 512 after 512 features).
  int fc_width = 128;
  // Dropout after each fully connected layer while training, 0..0.95. Default 0 (rendered data
  // is unlimited; the paper's 0.8 fought overfitting of 3725 images).
  double dropout = 0.0;
  RotationOutput rotation = RotationOutput::kQuaternion;
  // Two input channels holding each pixel's x and y (-1..1) next to B, G, R ("CoordConv", Liu et
  // al. 2018). Convolutions and global average pooling are blind to where in the crop a feature
  // is, so without them the logo's position can only be read relative to the ball's rim, which
  // a small network learns slowly; with them the pooled features can hold the logo's centroid
  // directly. Default true.
  bool coordinate_channels = true;

  // Empty if usable, else the first problem.
  std::string validate() const;
  // The architecture as JSON text, and back (throws std::invalid_argument naming the field).
  std::string to_json() const;
  static NetworkConfig from_json(const std::string& text);
  // "field: a vs b" for each architecture field that differs; empty if the same network.
  std::vector<std::string> differences(const NetworkConfig& other) const;
  // Multiply-adds of one forward pass (convolutions and linear layers).
  double multiply_adds() const;
};

struct TrainingConfig {
  int epochs = 20;
  // Crops per step. Default 32: on a CPU budget the number of steps limits, not the data.
  int batch = 32;
  std::string optimizer = "adam";   // "adam" or "sgd" (momentum 0.9, Nesterov)
  double learning_rate = 2e-3;
  // The learning rate falls along half a cosine to final_lr_fraction * learning_rate at the end
  // (a short budget converges much further with a decaying rate than with a constant one).
  double final_lr_fraction = 0.02;
  double weight_decay = 0.0;
  // Default kSquared: Table II's best (the dissertation's text calls the absolute-value variant
  // the best, its table lists the squared one first); the squared loss also learns the pose far
  // faster here (docs/spin.md).
  LossNorm loss = LossNorm::kSquared;
  // Compare the pose head's output scaled to unit length (quaternion; axis-angle: the axis) with
  // the target, instead of the raw output (the paper). Where the crop leaves the turn about the
  // logo's centre in doubt, the optimum of the raw output is a mean of the candidate
  // quaternions, which shrinks towards zero; a unit output cannot shrink. Default false (the
  // paper's loss): with the squared loss it made no clear difference.
  bool normalize_pose = false;
  // Share of the samples held out for validation (never trained on). Default 0.1.
  double validation_fraction = 0.1;
  // Augmentation: each training crop turned by a random multiple of 90 degrees about the view
  // axis (the label turned with it), and Gaussian pixel noise of this standard deviation as a
  // fraction of the 0..255 range (the paper: 5 %).
  bool quarter_turns = true;
  double noise_fraction = 0.05;
  std::uint64_t seed = 1;
  // Metrics on the validation set every this many epochs (and after the last). Default 1.
  int validate_every = 1;

  std::string validate() const;
  std::string to_json() const;
};

// One labelled crop.
struct LabelledCrop {
  cv::Mat image;                       // CV_8UC3, input_size x input_size
  bool visible = false;                // the logo centre faces the camera (logo_view.z < 0)
  Eigen::Quaterniond view_from_ball = Eigen::Quaterniond::Identity();
};

struct LogoPrediction {
  double visibility = -1;              // -1 .. 1
  Eigen::Quaterniond view_from_ball = Eigen::Quaterniond::Identity();  // unit
  Eigen::Vector3d logo_view = Eigen::Vector3d::UnitZ();                // view_from_ball * (0,0,1)
  bool finite = true;                  // false: the network gave a non-finite or zero pose
};

// Table 4.3's metrics over a labelled set.
struct Metrics {
  int crops = 0;
  double loss = 0;                     // mean conditional loss
  double accuracy = 0;                 // visibility classified right (score > threshold), 0..1
  // Over the crops truly visible that the net calls visible: the angle between predicted and
  // true logo_view [deg] (vector angle) and the geodesic distance 2 acos |<q, q_true>| [deg].
  int scored = 0;
  double mean_vector_angle_deg = 0;
  double median_vector_angle_deg = 0;
  double mean_geodesic_deg = 0;
  double median_geodesic_deg = 0;
  std::string to_json() const;
};

struct EpochReport {
  int epoch = 0;                       // 1-based
  int epochs = 0;
  double learning_rate = 0;
  double train_loss = 0;               // mean over the epoch's batches
  double seconds = 0;                  // wall time since training began
  bool validated = false;
  Metrics validation;
};

class ModelFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class LogoCnn {
 public:
  // A new network with weights drawn from `init_seed`. Throws std::invalid_argument for a bad
  // config.
  explicit LogoCnn(const NetworkConfig& config, std::uint64_t init_seed = 1);
  ~LogoCnn();
  LogoCnn(LogoCnn&&) noexcept;
  LogoCnn& operator=(LogoCnn&&) noexcept;

  // Reads a model file; `expected` (if given) is the architecture the caller needs. Throws
  // ModelFileError "<path>: <what is wrong>".
  static LogoCnn load(const std::string& path, const NetworkConfig* expected = nullptr);
  // Writes the model file (see the top of this header); `training_json` is stored as is (a JSON
  // object, e.g. TrainingConfig::to_json plus metrics). Throws ModelFileError on I/O failure.
  void save(const std::string& path, const std::string& training_json = "{}") const;

  // One forward pass over all crops (batched; evaluation mode, no gradients). Each crop must be
  // CV_8UC3 of input_size x input_size (throws std::invalid_argument naming the crop's index).
  std::vector<LogoPrediction> predict(const std::vector<cv::Mat>& crops) const;
  // The raw network outputs per crop: [visibility, pose...] (for tests and the loss).
  std::vector<std::vector<float>> raw_outputs(const std::vector<cv::Mat>& crops) const;

  const NetworkConfig& config() const;
  const std::string& training_json() const;  // as stored in the file ("{}" for a new network)
  std::int64_t parameter_count() const;

 public:
  struct Impl;  // the libtorch side, defined in the library's sources only

 private:
  friend struct LogoCnnAccess;
  std::unique_ptr<Impl> impl_;
};

// The pose head's values for a rotation (the training target), and the rotation of head
// values (normalised; `finite` false where they do not define one).
std::vector<float> pose_target(const Eigen::Quaterniond& view_from_ball, RotationOutput r);
Eigen::Quaterniond pose_from_outputs(const float* pose, RotationOutput r, bool* finite = nullptr);

// The conditional loss (mean over rows) of network outputs [o_v, o_1..o_n] against targets
// [t_v (-1 / +1), t_1..t_n]: the same function training minimises. `normalize_pose`: the pose
// outputs are scaled to unit length first (TrainingConfig::normalize_pose; `rotation` says which
// of them: all four of a quaternion, the axis of an axis-angle).
double conditional_loss(const std::vector<std::vector<float>>& outputs,
                        const std::vector<std::vector<float>>& targets, LossNorm norm = LossNorm::kSquared,
                        bool normalize_pose = false, RotationOutput rotation = RotationOutput::kQuaternion);

// Augmentation: the crop turned by k quarter turns (clockwise on screen, as the image is shown
// with y down) and the label turned with it: a rotation of +k * 90 degrees about the view z
// axis, pre-multiplied onto view_from_ball.
cv::Mat turn_crop(const cv::Mat& crop, int quarter_turns);
Eigen::Quaterniond turn_label(const Eigen::Quaterniond& view_from_ball, int quarter_turns);

// Metrics of `model` over `crops` (batches of `batch`), visible where the score > threshold.
Metrics evaluate(const LogoCnn& model, const std::vector<LabelledCrop>& crops, int batch = 64,
                 double visibility_threshold = 0.0, LossNorm norm = LossNorm::kSquared, bool normalize_pose = false);

struct TrainingResult {
  LogoCnn model;
  std::vector<EpochReport> history;
  int train_crops = 0, validation_crops = 0;
};

// Trains a new network on `crops`: a seeded shuffle holds out validation_fraction, the rest is
// trained on with the conditional loss and the augmentation. Deterministic for a seed when
// torch runs on one thread. `on_epoch` is called after each epoch, `on_batch(done, total)`
// after each batch of the whole run (progress display); either may be empty.
TrainingResult train(const std::vector<LabelledCrop>& crops, const NetworkConfig& network,
                     const TrainingConfig& training, const std::function<void(const EpochReport&)>& on_epoch = {},
                     const std::function<void(int, int)>& on_batch = {});
// Continues training a copy of `initial` (its weights and batch-norm statistics, its
// architecture; `initial` itself is left as it is) exactly as train() above trains a new network:
// the same split, schedule (warm-up, cosine decay from learning_rate) and augmentation. A fresh
// optimiser: Adam's moments are not in the model file, the warm-up lets them settle.
TrainingResult train(const std::vector<LabelledCrop>& crops, const LogoCnn& initial, const TrainingConfig& training,
                     const std::function<void(const EpochReport&)>& on_epoch = {},
                     const std::function<void(int, int)>& on_batch = {});

// torch's intra-op thread count for this process (command line tools only; >= 1).
void set_torch_threads(int threads);
int torch_threads();

}  // namespace topspin::logo_cnn
