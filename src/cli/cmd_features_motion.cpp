// `transgesture features motion` (exp maps of a joint set) and `features positions`
// (world positions of every joint and end site).
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "motion/motion_features.hpp"
#include "registry.hpp"
#include "transgesture/bvh.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"
#include "util/npy.hpp"

namespace {

struct Args {
  std::string in, out, joints = "upper-body";
  double fps = 0;  // 0: keep the file's rate
};

transgesture::Motion load(const Args& a) {
  transgesture::Motion m = transgesture::read_bvh(a.in);
  if (a.fps > 0) m = transgesture::resample_motion(m, a.fps);
  return m;
}

void run_motion(const Args& a) {
  const transgesture::Motion m = load(a);
  const std::vector<int> joints = transgesture::resolve_joint_set(m.skeleton, a.joints);
  const transgesture::FrameMatrix e = transgesture::motion_expmaps(m, joints);
  std::vector<float> rows(e.size());
  for (Eigen::Index i = 0; i < e.size(); ++i) rows[i] = static_cast<float>(e.data()[i]);
  transgesture::write_npy(a.out, rows.data(), e.rows(), e.cols());
}

void run_positions(const Args& a) {
  const transgesture::Motion m = load(a);
  const transgesture::FrameMatrix p = transgesture::joint_positions(m);
  transgesture::write_npy(a.out, p.data(), p.rows(), p.cols());
  std::string names;
  for (const transgesture::Joint& j : m.skeleton.joints) names += j.name + "\n";
  std::filesystem::path txt(a.out);
  txt.replace_extension(".joints.txt");
  transgesture::write_file_atomic(txt, names);
}

transgesture::cli::Register reg([](CLI::App& app) {
  CLI::App* g = transgesture::cli::group(app, "features", "Extract features");
  auto args = std::make_shared<Args>();
  CLI::App* mo = g->add_subcommand("motion", "BVH -> float32 [frames, 3*joints] exponential maps (radians)");
  mo->add_option("input", args->in, "Input BVH file")->required();
  mo->add_option("--out", args->out, "Output .npy")->required();
  mo->add_option("--joints", args->joints,
                 "Joint set: upper-body (default), upper-body-fingers, full-body, all, or a file of names");
  mo->add_option("--fps", args->fps, "Resample to this frame rate (default: keep the file's)");
  mo->callback([args] { run_motion(*args); });

  auto pargs = std::make_shared<Args>();
  CLI::App* po = g->add_subcommand("positions", "BVH -> float64 [frames, 3*n] world positions of all joints and end sites");
  po->add_option("input", pargs->in, "Input BVH file")->required();
  po->add_option("--out", pargs->out, "Output .npy (names go to OUT.joints.txt)")->required();
  po->add_option("--fps", pargs->fps, "Resample to this frame rate (default: keep the file's)");
  po->callback([pargs] { run_positions(*pargs); });
});

}  // namespace
