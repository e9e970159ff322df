#pragma once
// Float denormals flushed to zero, as results (FTZ) and as operands (DAZ), on this thread
// for the life of one object; the caller's floating-point control word comes back at its
// end. For the simd kernel (simd/simd_deformer.cpp): a probe stretched along its own axes
// has a log-stretch Y whose off-diagonal terms are rounding residues (1e-17 down to 1e-35),
// and their weighted products in exp(Ȳ) underflow float. Intel cores take a microcode
// assist for every denormal result or operand: probedeform bench --backend simd --points
// 1000000 --probes 8 --weights cutoff --io none (whose rig is such) took 15.9-16.4 ms
// without the flush, 8.9-9.3 ms with it (2 threads of a Xeon with AVX-512; a Zen 5 took
// 7.2-7.3 ms unflushed: AMD's cores pay little). A denormal float is below 1.2e-38 in
// magnitude: flushing one changes no result by anything float32 can resolve.
//
// x86-64 only (MXCSR, which SSE, AVX and AVX-512 all obey); elsewhere it does nothing.
#if defined(__x86_64__) || defined(_M_X64)
#include <xmmintrin.h>
#define PROBEDEFORM_HAS_MXCSR 1
#endif

namespace probedeform {

class FlushDenormals {
 public:
#if defined(PROBEDEFORM_HAS_MXCSR)
  FlushDenormals() : saved_(_mm_getcsr()) { _mm_setcsr(saved_ | kFlushToZero | kDenormalsAreZero); }
  ~FlushDenormals() { _mm_setcsr(saved_); }
#else
  FlushDenormals() = default;
#endif
  FlushDenormals(const FlushDenormals&) = delete;
  FlushDenormals& operator=(const FlushDenormals&) = delete;

 private:
#if defined(PROBEDEFORM_HAS_MXCSR)
  static constexpr unsigned kFlushToZero = 0x8000;       // MXCSR bit 15
  static constexpr unsigned kDenormalsAreZero = 0x0040;  // MXCSR bit 6
  unsigned saved_;
#endif
};

}  // namespace probedeform
