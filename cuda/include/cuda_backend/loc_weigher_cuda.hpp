// cuda_backend/loc_weigher_cuda.hpp: the localiser's weighing on the GPU (estimator/loc_weigher.hpp).
//
// Plain C++ (no CUDA types). estimator::Localizer(make_loc_weigher_cuda()) localises with every
// particle's scan likelihood computed on the GPU and everything else on the host, bit-identical
// to the CPU localiser (tests/cuda/test_cuda_localizer.cpp); docs/localisation.md has the design
// and its costs.
//
// Memory: init() allocates, on the current device and one stream it creates, the particles'
// poses and log weights (16 bytes each), the outputs (8 bytes each) and the map with its grid
// index at the localiser's capacities; set_map() and weigh() copy into them, never allocate.
// weigh() copies the particles up, runs one kernel, copies the outputs down and waits.
// Errors: every CUDA call is checked; a failure returns kBackendError and last_error() names the
// call, the CUDA error, file and line. Threading: the owning Localizer's thread.
#pragma once

#include <memory>

#include "estimator/loc_weigher.hpp"

namespace poleslam::cuda_backend {

/// A GPU weigher (nothing touches the GPU before init()).
std::unique_ptr<estimator::LocWeigher> make_loc_weigher_cuda();

}  // namespace poleslam::cuda_backend
