// BVH motion files: parse any valid hierarchy (ROOT/JOINT/End Site, 3 or 6 channels in any
// order, CRLF or LF) and write files that round-trip and open in Blender-style readers.
#pragma once
#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace transgesture {

enum class Channel { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };

const char* channel_name(Channel c);
inline bool is_rotation(Channel c) { return c >= Channel::Xrotation; }

// A joint or an end site. End sites have no channels and are named "<parent>_Nub".
struct Joint {
  std::string name;
  int parent = -1;                        // index into Skeleton::joints, -1 for the root
  std::array<double, 3> offset{0, 0, 0};  // OFFSET, in file units (cm for GENEA)
  std::vector<Channel> channels;
  bool end_site = false;
  int first_channel = 0;                  // column of this joint's first channel in a frame
};

struct Skeleton {
  std::vector<Joint> joints;  // file order; parents come before children
  int NumChannels() const;
  // Index of the joint named exactly `name`, or -1.
  int Find(const std::string& name) const;
  // Index of the joint named exactly `name`; throws Error listing the nearest names.
  int Require(const std::string& name) const;
};

struct Motion {
  Skeleton skeleton;
  double frame_time = 1.0 / 30.0;  // seconds
  int num_frames = 0;
  std::vector<double> values;      // [num_frames, skeleton.NumChannels()], row major, degrees/units
  double FrameRate() const { return 1.0 / frame_time; }
  double* Frame(int f) { return values.data() + static_cast<size_t>(f) * skeleton.NumChannels(); }
  const double* Frame(int f) const { return values.data() + static_cast<size_t>(f) * skeleton.NumChannels(); }
};

// Parses BVH text; `source` names the file in error messages ("file:line: what").
Motion parse_bvh(const std::string& text, const std::string& source = "<bvh>");
Motion read_bvh(const std::filesystem::path& path);
std::string format_bvh(const Motion& motion);
void write_bvh(const std::filesystem::path& path, const Motion& motion);  // atomic

}  // namespace transgesture
