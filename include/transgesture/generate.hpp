// Offline generation: the streaming pipeline (stream.hpp) fed a whole clip and run to the end,
// so `generate` writes exactly the frames a live stream would produce.
#pragma once
#include <filesystem>
#include <vector>

#include "transgesture/audio.hpp"
#include "transgesture/stream.hpp"

namespace transgesture {

struct Generated {
  Motion motion;           // full BVH at the model's fps on the model's skeleton
  std::vector<float> raw;  // [frames, output_dim]: network output, normalised, unsmoothed
};

// `name` is used in error messages. Throws Error if the audio has no samples.
Generated generate(const Generator& gen, const Audio& audio, const std::string& name = "audio");

// Reads `wav`, writes `out_bvh` (and `raw_npy` unless empty), atomically. Returns frames.
int generate_file(const Generator& gen, const std::filesystem::path& wav,
                  const std::filesystem::path& out_bvh, const std::filesystem::path& raw_npy = {});

// Every *.wav (case-insensitive) of `in_dir`, in name order, to out_dir/<stem>.bvh (and
// <stem>.npy with raw), on `threads` workers with progress on stderr. A file that fails is
// reported and skipped; returns the number that failed (the first error message in `first_error`).
int generate_folder(const Generator& gen, const std::filesystem::path& in_dir,
                    const std::filesystem::path& out_dir, bool raw, int threads,
                    std::string* first_error = nullptr);

}  // namespace transgesture
