// units/hd.hpp: one macro makes shared maths (the per-particle functions, wrap_angle) callable
// from CPU loops and CUDA kernels.
#pragma once

#if defined(__CUDACC__)
#define PS_HD __host__ __device__
#define PS_HD_INLINE __host__ __device__ __forceinline__
#elif defined(POLESLAM_HD_LOCAL)
// A host translation unit built for a wider instruction set (estimator/src/isa/): its copies
// of the per-particle functions get internal linkage, so the linker can never hand them to
// the baseline code (which must run on any x86-64) in place of the baseline copies.
#define PS_HD
#define PS_HD_INLINE static inline
#else
#define PS_HD
#define PS_HD_INLINE inline
#endif
