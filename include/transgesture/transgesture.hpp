// transgesture: co-speech gestures (BVH) from speech audio, offline or live.
//
//   #include "transgesture/transgesture.hpp"
//   using namespace transgesture;
//
//   const Generator gen = Generator::Load("model.safetensors");  // share across threads
//   // Offline: a WAV file to a BVH file (the stream below, run to the end).
//   generate_file(gen, "speech.wav", "gesture.bvh");
//   // Live: feed audio in any chunk size, take BVH frames as they become ready.
//   Stream s = gen.CreateStream();
//   std::vector<double> frame(gen.num_channels());
//   s.AcceptWaveform(16000, samples, n);   // float samples in [-1, 1]
//   s.Decode();
//   while (s.GetFrames(1, frame.data())) { /* one BVH motion frame */ }
//   s.InputFinished(); s.Decode();          // then take the tail the same way
//
// Latency: 12.5 ms (MFCC half window) + 200 ms (smoothing look-ahead, window 13); see stream.hpp.
#pragma once
#include "transgesture/bvh.hpp"
#include "transgesture/error.hpp"
#include "transgesture/generate.hpp"
#include "transgesture/model_file.hpp"
#include "transgesture/stream.hpp"
