// The embedded GENEA 2022 skeleton, parsed on first use (thread-safe static).
#include "motion/genea.hpp"

namespace transgesture {

const Motion& genea2022_rest_motion() {
  static const Motion motion = parse_bvh(genea2022_skeleton_bvh(), "<embedded genea2022.bvh>");
  return motion;
}

}  // namespace transgesture
