// Descriptor distances, written once for every module (frontend matching and stereo, plugins):
//  - Hamming: the number of differing bits of two binary strings of `num_bytes` bytes (ORB,
//    BRIEF, binarised SuperPoint). Uses the CPU's popcnt instruction when it has one (chosen
//    once at start-up), else a portable bit count; both give the same result.
//  - L2: the Euclidean distance sqrt(sum_k (a_k - b_k)^2) of two float vectors.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace cairn::core {

// Differing bits of a[0, num_bytes) and b[0, num_bytes); any num_bytes >= 0.
int HammingDistance(const std::uint8_t* a, const std::uint8_t* b, int num_bytes);

// The Hamming distances from `a` to `num_b` strings starting at b, b + step, b + 2 step, ...
// (the rows of a descriptor matrix with row stride `step` bytes), written to out[0, num_b).
// 32-byte strings take an unrolled path.
void HammingDistances(const std::uint8_t* a, const std::uint8_t* b, std::size_t step, int num_b,
                      int num_bytes, int* out);

// The portable bit count (no popcnt), for tests and as the fallback.
int HammingDistancePortable(const std::uint8_t* a, const std::uint8_t* b, int num_bytes);

// Euclidean distance of a[0, n) and b[0, n).
inline float L2Distance(const float* a, const float* b, int n) {
  float s = 0.0f;
  for (int k = 0; k < n; ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(s);
}

}  // namespace cairn::core
