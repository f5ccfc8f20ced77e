// tg_make_model OUT.safetensors: a small untrained model file (random weights, plausible
// statistics) so the install test has a model without training one. Build tree only.
#include <cstdio>
#include <exception>

#include "model/model_file.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT.safetensors\n", argv[0]);
    return 2;
  }
  try {
    transgesture::ModelConfig c;
    c.hidden = 32;  // small: the test checks plumbing, not quality
    transgesture::save_model(argv[1], transgesture::untrained_model(c, 1));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tg_make_model: %s\n", e.what());
    return 1;
  }
  return 0;
}
