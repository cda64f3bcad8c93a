// Private to topspin_logo_cnn_lib: the libtorch network behind logo_cnn.h, shared by its two
// translation units (logo_cnn.cpp: network, loss, file, inference; logo_cnn_train.cpp: training).
// Includes <torch/torch.h>; never include it from a public header.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "topspin/logo_cnn/logo_cnn.h"

namespace topspin::logo_cnn {

// A residual basic block (He et al. 2016, Fig. 2 left): two 3x3 convolutions with batch norm, the
// input added back (through a strided 1x1 convolution where the width or resolution changes).
struct BasicBlockImpl : torch::nn::Module {
  BasicBlockImpl(int in, int out, int stride);
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr}, shortcut_conv{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr}, bn2{nullptr}, shortcut_bn{nullptr};
};
TORCH_MODULE(BasicBlock);

// The whole network: stem, stages, global average pooling, two fully connected layers, head.
// forward: (B x 3 x S x S) float, normalised as by `to_input` -> (B x (1 + pose outputs)), column
// 0 the tanh visibility, the rest the raw pose head.
struct LogoNetImpl : torch::nn::Module {
  explicit LogoNetImpl(const NetworkConfig& config);
  torch::Tensor forward(const torch::Tensor& x);
  NetworkConfig config;
  torch::nn::Conv2d stem{nullptr};
  torch::nn::BatchNorm2d stem_bn{nullptr};
  torch::nn::Sequential blocks{nullptr};
  torch::nn::Linear fc1{nullptr}, fc2{nullptr}, head{nullptr};
  torch::nn::Dropout dropout{nullptr};
};
TORCH_MODULE(LogoNet);

struct LogoCnn::Impl {
  NetworkConfig config;
  std::string training_json = "{}";
  LogoNet net{nullptr};
};

// What train() needs of a LogoCnn besides the public interface.
struct LogoCnnAccess {
  static LogoNet& net(LogoCnn& m) { return m.impl_->net; }
  static const LogoNet& net(const LogoCnn& m) { return m.impl_->net; }
  static const LogoCnn::Impl* impl(const LogoCnn& m) { return m.impl_.get(); }
  static LogoCnn::Impl* impl(LogoCnn& m) { return m.impl_.get(); }
};

// Pixel normalisation of the network input: (value - 128) / 64, so 0..255 maps to about -2..2.
inline constexpr float kInputOffset = 128.0f;
inline constexpr float kInputScale = 1.0f / 64.0f;

// Crops (CV_8UC3, size x size; checked) -> (B x 3 x size x size) float, normalised, channels in
// the crop's BGR order.
torch::Tensor to_input(const std::vector<cv::Mat>& crops, int size);
// Per-row conditional loss (B) of outputs (B x (1+n)) against targets (B x (1+n)), t_v in {-1, 1}.
// normalize_pose: see TrainingConfig::normalize_pose.
torch::Tensor conditional_loss_rows(const torch::Tensor& outputs, const torch::Tensor& targets, LossNorm norm,
                                    bool normalize_pose, RotationOutput rotation);
// Predictions from network outputs (B x (1+n)).
std::vector<LogoPrediction> predictions_from(const torch::Tensor& outputs, RotationOutput r);

}  // namespace topspin::logo_cnn
