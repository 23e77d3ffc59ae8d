#include <gtest/gtest.h>

#include "cairn/sim/world.h"

namespace cairn::sim {
namespace {
TEST(World, Placeholder) { SUCCEED(); }
}  // namespace
}  // namespace cairn::sim
