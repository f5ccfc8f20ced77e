// Dataset layouts beyond GENEA 2022, and the split of layouts that have none.
//
//   genea  DIR/{trn,val}/{wav,bvh}/, DIR/tst/wav/ (the split is the folders)
//   beat   DIR/<speaker>/<speaker>_<name>_<...>.{wav,bvh} (+ annotations, ignored)
//   zeggs  DIR/<NNN>_<Style>_<...>.{wav,bvh}: one folder of takes
//   flat   every .wav and .bvh under DIR, paired by stem (Trinity Recording_NNN, or
//          Audio/ + Motion/ sub-folders)
// Without a split: `split_file` (CSV lines "stem,set", set trn|val|tst) or a seeded random
// validation fraction, stratified by speaker (beat) or style (zeggs).
#pragma once
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "data/dataset.hpp"

namespace transgesture {

struct LayoutOptions {
  std::string layout;                  // genea | beat | zeggs | flat; empty = detect
  std::filesystem::path split_file;    // stem,set lines; empty = random fraction
  std::optional<double> val_fraction;  // default 0.1
  uint64_t seed = 0;
};

struct LayoutScan {
  DatasetLayout layout;   // takes with their split, problems (unpaired files, ...)
  std::string name;       // the layout used
  std::string detection;  // why, for the output: "detected zeggs: 12 takes named NNN_Style_..."
  nlohmann::json split;   // how the split was made; written into the cache index
};

// Scans `dir` in the given or detected layout and assigns the split. Throws Error for a
// missing folder, an unknown layout, a bad split file (naming the line) or no training take.
LayoutScan scan_layout(const std::filesystem::path& dir, const LayoutOptions& options);

// "stem,set" lines of every take, to reproduce the split with --split-file.
std::string split_csv(const DatasetLayout& layout);

// Empty when `take` has the hierarchy of `first`; otherwise what differs, naming the first
// joint that does (name, parent or channels), e.g. "joint 5 is 'Spine2', the first take has 'Spine1'".
std::string skeleton_difference(const Skeleton& take, const Skeleton& first);

}  // namespace transgesture
