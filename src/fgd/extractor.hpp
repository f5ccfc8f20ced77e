// FGD feature extractors: training (as the GENEA numerical evaluations' train_AE.py does),
// the extractor file, and the Fréchet Gesture Distance between two sets of motions.
//
// Samples are windows of `window` frames (half-window stride; the last window starts before
// frames − window, as in the reference) of world joint positions of the extractor's joints at
// its frame rate, z-normalised per dimension with the training set's mean and population std
// (std 1 for a dimension that never moves).
//
// Extractor file (safetensors): the net's parameters and BN buffers under the reference's
// state_dict names (F32), "norm.mean" / "norm.std" (F64, [dims]). Metadata: format =
// "transgesture-fgd", version = "1", window, fps, joints (JSON list), training (JSON: data
// source, clips, frames, windows, settings, final loss), checksum ("fnv1a64:..." of the tensors,
// checked on load). Two FGD numbers are comparable only when their extractors' checksums match.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "motion/skeleton.hpp"
#include "transgesture/bvh.hpp"

namespace transgesture::fgd {

struct FgdTrainConfig {
  int window = 30;           // frames per sample (the reference reports 30, 60 and 90)
  int epochs = 10;
  int batch = 64;            // drop_last, as the reference's DataLoader
  double lr = 5e-4, beta1 = 0.5, beta2 = 0.999;
  uint64_t seed = 1;
  std::string joints = "upper-body";  // joint set (name or file)
  double fps = 30.0;
  bool progress = true;
  void Validate() const;
};

struct FgdExtractor {
  int window = 30;
  double fps = 30.0;
  std::vector<std::string> joints;
  std::vector<double> mean, std;   // [3·joints]
  std::vector<float> params, buffers;
  int64_t batches_tracked = 0;
  nlohmann::json training = nlohmann::json::object();
  std::string checksum;            // set by save/load
  int dim() const { return static_cast<int>(joints.size()) * 3; }
  // One line for reports: window, joints, training data and checksum.
  std::string describe() const;
};

// World positions [frames, 3·joints] of the named joints at `fps` (resampled if needed).
FrameMatrix motion_positions(const Motion& m, const std::vector<std::string>& joints, double fps);

// The .bvh files (any case of the extension) of a file or folder, sorted by name; a GENEA-layout
// root means ROOT/trn/bvh. Error if there are none.
std::vector<std::filesystem::path> bvh_files(const std::filesystem::path& path);
// Each of bvh_files(path) read as motion_positions. `names` (if not null) receives their stems.
std::vector<FrameMatrix> load_bvh_positions(const std::filesystem::path& path, const std::vector<std::string>& joints,
                                            double fps, std::vector<std::string>* names = nullptr);
// The joint names of a set (name or file) in `skeleton`'s order.
std::vector<std::string> joint_names(const Skeleton& skeleton, const std::string& spec);

// Windows of each clip, flattened to rows [window·dim], z-normalised with mean/std if given.
FrameMatrix make_windows(const std::vector<FrameMatrix>& clips, int window, const std::vector<double>* mean = nullptr,
                         const std::vector<double>* std = nullptr);

// Trains an extractor on clips of positions (each [frames, 3·joints] for `joints`);
// `data` describes where they came from (stored in the file).
FgdExtractor train_extractor(const std::vector<FrameMatrix>& clips, const std::vector<std::string>& joints,
                             const FgdTrainConfig& config, const nlohmann::json& data);

void save_extractor(const std::filesystem::path& path, FgdExtractor& e);  // sets e.checksum
FgdExtractor load_extractor(const std::filesystem::path& path);

// Features [windows, 32] of normalised windows (make_windows with the extractor's stats).
FrameMatrix extract_features(const FgdExtractor& e, const FrameMatrix& windows);

struct FgdResult {
  double feature = 0;  // FGD on the extractor's features
  double raw = 0;      // Fréchet distance of the normalised windows themselves
  int windows_gt = 0, windows_pred = 0;
  nlohmann::json to_json() const;
};
// FGD between two sets of clips of positions on the extractor's joints.
FgdResult fgd_between(const FgdExtractor& e, const std::vector<FrameMatrix>& gt, const std::vector<FrameMatrix>& pred);

}  // namespace transgesture::fgd
