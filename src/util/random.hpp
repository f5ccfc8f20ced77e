// Random numbers that are the same on every platform (std distributions are not).
#pragma once
#include <random>

namespace transgesture {

// Uniform [0, 1) from the top 53 bits of one draw.
inline double uniform01(std::mt19937_64& rng) { return double(rng() >> 11) * 0x1.0p-53; }

}  // namespace transgesture
