// Fuzz entry point of the crop folder format (plugins/vision/nodes/crop_folder_format.h), the
// file parsing and decoding of vision/CropFolderSource: used by the libFuzzer target
// tests/fuzz/fuzz_crop_folder.cpp and replayed over its corpus in the normal build
// (crop_folder_test.cpp).
//
// Input layout: the bytes up to the first 0 byte are an index.csv text, up to the second 0 byte a
// file name, the rest a PNG file. Checks (a failure aborts with the reason): the parser and the
// decoder never throw; every parsed record has finite numbers, a file name that parses to its
// stamp, and survives a write + parse round trip bit for bit; a decoded crop is 8-bit grey or
// BGR within kMaxCropSide, else carries a problem and no image.
#pragma once

#include <cstddef>
#include <cstdint>

namespace topspin::vision::testing {

int fuzz_crop_folder(const std::uint8_t* data, std::size_t size);

}  // namespace topspin::vision::testing
