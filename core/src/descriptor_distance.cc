#include "cairn/core/descriptor_distance.h"

#include <cstring>

namespace cairn::core {
namespace {

// SWAR bit count of 8 bytes (no popcnt needed).
int PopCount64Portable(std::uint64_t v) {
  v = v - ((v >> 1) & 0x5555555555555555ULL);
  v = (v & 0x3333333333333333ULL) + ((v >> 2) & 0x3333333333333333ULL);
  v = (v + (v >> 4)) & 0x0F0F0F0F0F0F0F0FULL;
  return static_cast<int>((v * 0x0101010101010101ULL) >> 56);
}

int PopCount8Portable(unsigned v) {
  int n = 0;
  for (; v != 0; v &= v - 1) ++n;
  return n;
}

void HammingRowsPortable(const std::uint8_t* a, const std::uint8_t* b, std::size_t step, int num_b,
                         int num_bytes, int* out) {
  for (int j = 0; j < num_b; ++j, b += step) out[j] = HammingDistancePortable(a, b, num_bytes);
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define CAIRN_CORE_HAVE_POPCNT_DISPATCH 1

__attribute__((target("popcnt"))) int HammingPopcnt(const std::uint8_t* a, const std::uint8_t* b,
                                                    int num_bytes) {
  int d = 0;
  int i = 0;
  for (; i + 8 <= num_bytes; i += 8) {
    std::uint64_t x, y;
    std::memcpy(&x, a + i, 8);
    std::memcpy(&y, b + i, 8);
    d += __builtin_popcountll(x ^ y);
  }
  for (; i < num_bytes; ++i) d += __builtin_popcount(static_cast<unsigned>(a[i] ^ b[i]));
  return d;
}

__attribute__((target("popcnt"))) void HammingRowsPopcnt(const std::uint8_t* a,
                                                         const std::uint8_t* b, std::size_t step,
                                                         int num_b, int num_bytes, int* out) {
  if (num_bytes == 32) {
    std::uint64_t x[4];
    std::memcpy(x, a, 32);
    for (int j = 0; j < num_b; ++j, b += step) {
      std::uint64_t y[4];
      std::memcpy(y, b, 32);
      out[j] =
          static_cast<int>(__builtin_popcountll(x[0] ^ y[0]) + __builtin_popcountll(x[1] ^ y[1]) +
                           __builtin_popcountll(x[2] ^ y[2]) + __builtin_popcountll(x[3] ^ y[3]));
    }
    return;
  }
  for (int j = 0; j < num_b; ++j, b += step) out[j] = HammingPopcnt(a, b, num_bytes);
}

using HammingFn = int (*)(const std::uint8_t*, const std::uint8_t*, int);
using HammingRowsFn = void (*)(const std::uint8_t*, const std::uint8_t*, std::size_t, int, int,
                               int*);
const bool kHasPopcnt = __builtin_cpu_supports("popcnt");
const HammingFn kHamming = kHasPopcnt ? HammingPopcnt : HammingDistancePortable;
const HammingRowsFn kHammingRows = kHasPopcnt ? HammingRowsPopcnt : HammingRowsPortable;
#endif

}  // namespace

int HammingDistancePortable(const std::uint8_t* a, const std::uint8_t* b, int num_bytes) {
  int d = 0;
  int i = 0;
  for (; i + 8 <= num_bytes; i += 8) {
    std::uint64_t x, y;
    std::memcpy(&x, a + i, 8);
    std::memcpy(&y, b + i, 8);
    d += PopCount64Portable(x ^ y);
  }
  for (; i < num_bytes; ++i) d += PopCount8Portable(static_cast<unsigned>(a[i] ^ b[i]));
  return d;
}

int HammingDistance(const std::uint8_t* a, const std::uint8_t* b, int num_bytes) {
#ifdef CAIRN_CORE_HAVE_POPCNT_DISPATCH
  return kHamming(a, b, num_bytes);
#else
  return HammingDistancePortable(a, b, num_bytes);
#endif
}

void HammingDistances(const std::uint8_t* a, const std::uint8_t* b, std::size_t step, int num_b,
                      int num_bytes, int* out) {
#ifdef CAIRN_CORE_HAVE_POPCNT_DISPATCH
  kHammingRows(a, b, step, num_b, num_bytes, out);
#else
  HammingRowsPortable(a, b, step, num_b, num_bytes, out);
#endif
}

}  // namespace cairn::core
