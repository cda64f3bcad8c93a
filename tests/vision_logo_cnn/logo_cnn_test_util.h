// Shared by the logo CNN tests: rendered labelled crops (the same renderer and labels as
// `topspin spin-train`), synthetic crops for tests that need no realism, a tiny network config
// that trains in seconds, and a per-process temp folder.
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "topspin/logo_cnn/logo_cnn.h"
#include "topspin/logo_cnn/spin_commands.h"

namespace topspin::logo_cnn::test {

// A fresh folder for one test, unique per process (ctest runs test cases in parallel).
inline std::filesystem::path temp_dir(const std::string& name) {
  const auto dir = std::filesystem::path(TOPSPIN_BINARY_DIR) / "tests" / "vision_logo_cnn_tmp" /
                   (name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// n rendered crops of seed `seed`; with TOPSPIN_TEST_IMAGES=/dir the first 32 go to a PNG sheet.
inline std::vector<LabelledCrop> rendered_crops(int n, std::uint64_t seed) {
  auto crops = render_labelled_crops(n, seed);
  if (const char* dir = std::getenv("TOPSPIN_TEST_IMAGES")) {
    cv::Mat sheet(64 * 4, 64 * 8, CV_8UC3, cv::Scalar(0, 0, 0));
    for (int i = 0; i < 32 && i < static_cast<int>(crops.size()); ++i) {
      cv::Mat tile = crops[static_cast<std::size_t>(i)].image.clone();
      // Green corner mark: the logo centre faces the camera.
      if (crops[static_cast<std::size_t>(i)].visible) cv::rectangle(tile, cv::Rect(0, 0, 5, 5), cv::Scalar(0, 255, 0), cv::FILLED);
      tile.copyTo(sheet(cv::Rect(64 * (i % 8), 64 * (i / 8), 64, 64)));
    }
    cv::imwrite(std::string(dir) + "/logo_cnn_crops_seed" + std::to_string(seed) + ".png", sheet);
  }
  return crops;
}

// A light ball of radius 22 px on a dark background with a dark dot at pixel offset `dot`
// from the centre (32, 32), plus pixel noise of seed `seed`.
inline cv::Mat synthetic_crop(const cv::Point2d& dot, std::uint64_t seed, int size = 64) {
  cv::Mat img(size, size, CV_8UC3, cv::Scalar(40, 40, 40));
  const double c = (size - 1) / 2.0;
  cv::circle(img, cv::Point(static_cast<int>(c + 0.5), static_cast<int>(c + 0.5)), 22, cv::Scalar(200, 210, 220), cv::FILLED);
  cv::circle(img, cv::Point(static_cast<int>(std::lround(c + dot.x)), static_cast<int>(std::lround(c + dot.y))), 4,
             cv::Scalar(20, 20, 20), cv::FILLED);
  cv::Mat noise(size, size, CV_8UC3);
  cv::theRNG().state = seed;
  cv::randn(noise, cv::Scalar(0, 0, 0), cv::Scalar(6, 6, 6));
  cv::add(img, noise, img, cv::noArray(), CV_8UC3);
  return img;
}

// A network small enough to train on a few hundred crops in seconds on one thread.
inline NetworkConfig tiny_network() {
  NetworkConfig n;
  n.base_width = 8;
  n.stages = 4;
  n.blocks_per_stage = 1;
  n.fc_width = 32;
  return n;
}

}  // namespace topspin::logo_cnn::test
