// The logo CNN's command line tools, registered by the vision plugin where libtorch and the
// rendered logo set (Embree) are built:
//   topspin spin-train  renders labelled spin-camera crops (RenderedLogoSet), trains the logo
//                       CNN (logo_cnn.h), writes the model file --out and, next to it, a JSON
//                       record of the run (configs, learning curve, final metrics); --init MODEL
//                       continues a trained model instead of a new network (the record names
//                       it and the runs that made it)
//   topspin spin-eval   Table 4.3's metrics of a model file on freshly rendered crops of a seed
// Both print their usage with --help. Nothing is written except the named --out paths.
#pragma once

#include <cstdint>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "topspin/logo_cnn/logo_cnn.h"

namespace topspin::logo_cnn {

int spin_train_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int spin_eval_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

// n crops of the spin camera ("overhead" of the default rig) rendered by RenderedLogoSet,
// labelled with their truth. Two rendered sets (seeds derived from `seed`) make alternate crops,
// on two threads where `threads` >= 2: the crops depend on the seed only, not on the threads.
// `progress(done, n)` is called as crops are made (may be empty).
std::vector<LabelledCrop> render_labelled_crops(int n, std::uint64_t seed,
                                                const std::function<void(int, int)>& progress = {}, int threads = 1);

// Labelled crops in a file (a cache of rendered crops between runs: rendering costs more than an
// epoch of training). Binary: a text line "topspin-logo-crops 1 <n> <seed> <size>", then per crop
// one byte visible, view_from_ball as 4 doubles (w, x, y, z), size*size*3 BGR bytes. read returns
// false if the file does not exist; throws std::runtime_error naming the file if it is damaged or
// holds other crops (another n, seed or size).
void write_crop_cache(const std::string& path, const std::vector<LabelledCrop>& crops, std::uint64_t seed);
bool read_crop_cache(const std::string& path, int n, std::uint64_t seed, int size, std::vector<LabelledCrop>& crops);

// The JSON record's path for a model file: the same path with the extension ".json"
// (logo_cnn.pt -> logo_cnn.json).
std::string record_path_for(const std::string& model_path);

}  // namespace topspin::logo_cnn
