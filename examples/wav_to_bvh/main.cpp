// wav_to_bvh MODEL.safetensors IN.wav OUT.bvh: speech to gestures with the inference library.
// Exit status: 0 done, 1 error (one line on stderr), 2 usage.
#include <cstdio>
#include <exception>

#include "transgesture/transgesture.hpp"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s MODEL.safetensors IN.wav OUT.bvh\n", argv[0]);
    return 2;
  }
  try {
    const transgesture::Generator gen = transgesture::Generator::Load(argv[1]);
    const int frames = transgesture::generate_file(gen, argv[2], argv[3]);
    std::printf("%s: %d frames at %g fps\n", argv[3], frames, gen.CaptureFrameRate());  // the capture rate
    return 0;
  } catch (const transgesture::Error& e) {  // every library failure, naming what failed
    std::fprintf(stderr, "wav_to_bvh: %s\n", e.what());
  } catch (const std::exception& e) {       // e.g. std::bad_alloc
    std::fprintf(stderr, "wav_to_bvh: %s\n", e.what());
  }
  return 1;
}
