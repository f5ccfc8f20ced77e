// Helpers of `fgd train` and `train --fgd`: motion of a feature cache as joint positions, and
// FGD of a training network's free-running output on the cache's val takes.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "data/dataset.hpp"
#include "fgd/extractor.hpp"
#include "train/train.hpp"

namespace transgesture::cli {

// Exp maps [frames, 3·cache joints] (raw, as stored) of the cache's skeleton -> positions of
// `joints` at fps (the other channels from the cache's template pose).
FrameMatrix cache_expmaps_to_positions(const DatasetCache& cache, const FrameMatrix& expmaps,
                                       const std::vector<std::string>& joints, double fps);

// Positions of every take of `split` in the cache.
std::vector<FrameMatrix> cache_positions(const DatasetCache& cache, const std::string& split,
                                         const std::vector<std::string>& joints, double fps);

// The joint names of a set in the cache's skeleton.
std::vector<std::string> cache_joint_names(const DatasetCache& cache, const std::string& spec);

// A checkpoint hook: generates the val takes free-running (then Savitzky-Golay 13/3, as
// `generate` smooths), and returns "epoch N: val FGD ... (extractor ...)".
CheckpointHook fgd_checkpoint_hook(const std::filesystem::path& cache_dir, const std::filesystem::path& extractor);

}  // namespace transgesture::cli
