// cuda/tools/diag_update.cu: one fastslam1_update_particle on a constructed particle, on the CPU
// and on the GPU, every resulting field printed side by side (the first H100 run found the
// fastslam1 CUDA update off the CPU's; this shows where). Standalone, outside the CMake build:
//   nvcc -O3 -std=c++17 --fmad=false --expt-relaxed-constexpr -diag-suppress=20012,780 \
//     -DPOLESLAM_MAX_LANDMARKS=20 -DPOLESLAM_MAX_OBSERVATIONS=32 -Iestimator/include \
//     -isystem=.deps/usr/include -arch=sm_90 cuda/tools/diag_update.cu \
//     build-gpu/estimator/libpoleslam_estimator.a -o build-carry/diag
// Built and its CPU half checked here; not yet run on a GPU (no machine came).
#include <cuda_runtime.h>
#include <cstdio>
#include <cstring>
#include "estimator/particle_steps.hpp"
#include "estimator/step_setup.hpp"
using namespace poleslam::estimator;
__global__ void k_diag(Particle* p, ScanContext sc, UpdateParams u, ParticleUpdateStats* st,
                       float* cs) {
  float s, c;
  ps_sincos(p->pose.theta_rad, &s, &c);
  cs[0] = c;
  cs[1] = s;
  fastslam1_update_particle(p, sc, u, st);
}
int main() {
  FilterConfig cfg;
  cfg.mode = Mode::kFastSlam1;
  UpdateParams u = make_update_params(cfg);
  Particle p{};
  p.pose = Pose2{1.0f, 2.0f, 0.3f};
  p.log_w = 0.0f;
  p.n = 6;
  for (int k = 0; k < 6; ++k) {
    float a = 0.3f + 0.4f * (k - 2.5f);
    p.lx[k] = 1.0f + 4.0f * cosf(a);
    p.ly[k] = 2.0f + 4.0f * sinf(a);
    p.pxx[k] = 1e-4f;
    p.pxy[k] = 1e-5f;
    p.pyy[k] = 2e-4f;
    p.seen[k] = 5;
    p.misses[k] = 0;
    p.last_seen[k] = 3;
    p.id[k] = -1;
  }
  Scan scan;
  scan.count = 5;
  for (int j = 0; j < 5; ++j) {
    float a = 0.4f * (j - 2.5f) + 0.002f * j;
    scan.obs[j].range_m = 4.0f + 0.01f * j;
    scan.obs[j].bearing_rad = a;
    scan.obs[j].known_id = -1;
  }
  ScanContext sc{};
  make_scan_context(scan, cfg.sensor, 4, &sc);
  Particle cpu = p;
  ParticleUpdateStats cst{};
  fastslam1_update_particle(&cpu, sc, u, &cst);
  Particle* dp;
  ParticleUpdateStats* dst;
  float* dcs;
  cudaMalloc(&dp, sizeof(Particle));
  cudaMalloc(&dst, sizeof(ParticleUpdateStats));
  cudaMalloc(&dcs, 8);
  cudaMemcpy(dp, &p, sizeof p, cudaMemcpyHostToDevice);
  cudaMemset(dst, 0, sizeof(ParticleUpdateStats));
  k_diag<<<1, 1>>>(dp, sc, u, dst, dcs);
  cudaError_t e = cudaDeviceSynchronize();
  printf("cuda %s\n", cudaGetErrorString(e));
  Particle gpu;
  float gcs[2];
  cudaMemcpy(&gpu, dp, sizeof gpu, cudaMemcpyDeviceToHost);
  cudaMemcpy(gcs, dcs, 8, cudaMemcpyDeviceToHost);
  float s, c;
  ps_sincos(p.pose.theta_rad, &s, &c);
  printf("cs cpu %a %a gpu %a %a\n", c, s, gcs[0], gcs[1]);
  printf("log_w cpu %.9g gpu %.9g n %d %d\n", cpu.log_w, gpu.log_w, cpu.n, gpu.n);
  for (int k = 0; k < (cpu.n > gpu.n ? cpu.n : gpu.n); ++k)
    printf(
        "k%d cpu %.7g %.7g P %.4g %.4g %.4g seen %d miss %d | gpu %.7g %.7g P %.4g %.4g %.4g seen "
        "%d miss %d\n",
        k, cpu.lx[k], cpu.ly[k], cpu.pxx[k], cpu.pxy[k], cpu.pyy[k], cpu.seen[k], cpu.misses[k],
        gpu.lx[k], gpu.ly[k], gpu.pxx[k], gpu.pxy[k], gpu.pyy[k], gpu.seen[k], gpu.misses[k]);
  printf("bytes equal %d\n", memcmp(&cpu, &gpu, sizeof cpu) == 0);
}
