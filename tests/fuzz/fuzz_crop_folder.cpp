// libFuzzer target: the crop folder format of vision/CropFolderSource and vision/CropWriter
// (plugins/vision/nodes/crop_folder_format.h): index.csv parsing, crop file names, PNG decoding;
// see tests/vision_logo_nodes/crop_folder_fuzz_entry.h.
//   build-fuzz/fuzz/fuzz_crop_folder -max_total_time=60 tests/fuzz/corpus/fuzz_crop_folder
#include <cstddef>
#include <cstdint>

#include "crop_folder_fuzz_entry.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return topspin::vision::testing::fuzz_crop_folder(data, size);
}
