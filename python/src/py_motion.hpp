// The Python Bvh object: a Motion (skeleton, frame time, values) owned by C++.
#pragma once
#include <string>
#include <vector>

#include "transgesture/bvh.hpp"

namespace tgpy {

struct PyBvh {
  transgesture::Motion motion;
};

// "joint.Channel" for every channel of a frame, in frame order.
inline std::vector<std::string> channel_names(const transgesture::Skeleton& sk) {
  std::vector<std::string> out;
  for (const transgesture::Joint& j : sk.joints)
    for (transgesture::Channel c : j.channels) out.push_back(j.name + "." + transgesture::channel_name(c));
  return out;
}

}  // namespace tgpy
