// libFuzzer harness for the BVH parser: any input must either parse or throw Error.
// A parsed motion must also survive writing and re-parsing.
#include <cstddef>
#include <cstdint>
#include <string>

#include "transgesture/bvh.hpp"
#include "transgesture/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const transgesture::Motion m = transgesture::parse_bvh(text, "fuzz.bvh");
    const transgesture::Motion again = transgesture::parse_bvh(transgesture::format_bvh(m), "rewritten.bvh");
    if (again.values.size() != m.values.size() || again.skeleton.joints.size() != m.skeleton.joints.size())
      __builtin_trap();
  } catch (const transgesture::Error&) {
  }
  return 0;
}
