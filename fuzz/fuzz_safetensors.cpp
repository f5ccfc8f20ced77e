// libFuzzer harness for the safetensors reader: any input must parse or throw Error, never
// crash, hang or allocate without bound. Whatever parses must survive a write/re-read round
// trip unchanged (the writer's canonical form is itself a valid file).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "model/safetensors.hpp"
#include "transgesture/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace transgesture;
  SafeTensors st;
  try {
    st = parse_safetensors(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz");
  } catch (const Error&) {
    return 0;
  }
  for (const auto& [name, t] : st.tensors) {
    (void)t.to_doubles();  // every dtype converts
  }
  const SafeTensors again = parse_safetensors(format_safetensors(st), "fuzz-rewrite");
  if (!(again == st)) std::abort();
  return 0;
}
