// estimator/hd.hpp: one macro makes per-particle maths callable from CPU loops and CUDA kernels.
#pragma once

#if defined(__CUDACC__)
#define PS_HD __host__ __device__
#define PS_HD_INLINE __host__ __device__ __forceinline__
#else
#define PS_HD
#define PS_HD_INLINE inline
#endif
