// The C++ side of the viewer checks (test_viewers.sh): our forward kinematics as the reference
// that Blender's BVH importer and three.js's BVHLoader must reproduce.
//   tg_fk_reference genea OUT.bvh            GENEA 2022 motion: 30 frames of random rotations
//                                            (+-40 degrees) on every humanoid-mapped joint
//   tg_fk_reference fk IN.bvh OUT.json F...  world positions (cm, BVH axes) of every joint and
//                                            end site, file order, at frames F
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "retarget/retarget_support.hpp"
#include "transgesture/error.hpp"
#include "util/fileio.hpp"

using namespace transgesture;

namespace {

void write_genea(const std::string& out) {
  const Motion& rest = genea2022_rest_motion();
  const auto joints = test::mapped_joints(builtin_humanoid_map(rest.skeleton));
  Motion m = test::random_motion(rest, joints, 30, 40.0, 11);
  m.frame_time = 1.0 / 30;
  write_file_atomic(out, format_bvh(m));
}

void write_fk(const std::string& in, const std::string& out, char** frames, int n) {
  const Motion m = read_bvh(in);
  const FrameMatrix p = joint_positions(m);  // [frames, 3 * joints]
  nlohmann::json j = {{"bvh", in}, {"frames", m.num_frames}, {"frame_time", m.frame_time}};
  for (const Joint& joint : m.skeleton.joints)
    j["joints"].push_back({{"name", joint.name}, {"parent", joint.parent}, {"end_site", joint.end_site}});
  for (int i = 0; i < n; ++i) {
    const int f = std::stoi(frames[i]);
    if (f < 0 || f >= m.num_frames) fail(in, "has no frame " + std::string(frames[i]));
    nlohmann::json rows = nlohmann::json::array();
    for (size_t k = 0; k < m.skeleton.joints.size(); ++k)
      rows.push_back({p(f, 3 * k), p(f, 3 * k + 1), p(f, 3 * k + 2)});
    j["positions"][std::to_string(f)] = rows;
  }
  write_file_atomic(out, j.dump() + "\n");
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "genea" && argc == 3) return write_genea(argv[2]), 0;
    if (mode == "fk" && argc >= 5) return write_fk(argv[2], argv[3], argv + 4, argc - 4), 0;
    std::fprintf(stderr, "usage: tg_fk_reference genea OUT.bvh | fk IN.bvh OUT.json FRAME...\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tg_fk_reference: %s\n", e.what());
    return 1;
  }
}
