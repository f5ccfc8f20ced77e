// libFuzzer harness: the model-file loader must turn any bytes into a model or an Error.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "model/model_file.hpp"
#include "transgesture/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const auto st = transgesture::parse_safetensors(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz");
    (void)transgesture::model_from_safetensors(st);
  } catch (const transgesture::Error&) {
  }
  return 0;
}
