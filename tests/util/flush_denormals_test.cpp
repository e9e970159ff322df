// FlushDenormals (util/flush_denormals.hpp): inside its scope a float product below the
// smallest normal is 0 and a denormal operand reads as 0; after it, the caller's behaviour
// (gradual underflow) is back.
#include <gtest/gtest.h>

#include <limits>

#include "util/flush_denormals.hpp"

namespace probedeform {
namespace {

// volatile: computed at run time, under the control word of the moment.
float product(float a, float b) {
  volatile float x = a, y = b;
  return x * y;
}

TEST(FlushDenormals, FlushesWithinItsScopeAndRestoresAfter) {
  const float tiny = std::numeric_limits<float>::min();  // smallest normal, 1.18e-38
  const float denormal = tiny / 4.0f;
  ASSERT_GT(product(tiny, 0.25f), 0.0f) << "the test machine flushes denormals already";
  {
    const FlushDenormals flush;
#if defined(__x86_64__) || defined(_M_X64)
    EXPECT_EQ(product(tiny, 0.25f), 0.0f);     // flush to zero
    EXPECT_EQ(product(denormal, 4.0f), 0.0f);  // denormals are zero
#endif
    EXPECT_EQ(product(tiny, 2.0f), 2.0f * tiny);  // normal numbers untouched
    {
      const FlushDenormals nested;  // restores the flushing state, not the default
    }
#if defined(__x86_64__) || defined(_M_X64)
    EXPECT_EQ(product(tiny, 0.25f), 0.0f);
#endif
  }
  EXPECT_EQ(product(tiny, 0.25f), denormal);
  EXPECT_EQ(product(denormal, 4.0f), tiny);
}

}  // namespace
}  // namespace probedeform
