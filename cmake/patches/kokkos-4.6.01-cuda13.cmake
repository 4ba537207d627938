# SPDX-License-Identifier: BSD-3-Clause
# Applied to the unpacked Kokkos 4.6.01 tree (PATCH_COMMAND, only when Kokkos_ENABLE_CUDA is on):
# CUDA 13 changed three runtime signatures that Kokkos' Cuda instance wrappers call.
#   cudaGraphAddDependencies: a cudaGraphEdgeData* argument before the count;
#   cudaMemAdvise / cudaMemPrefetchAsync: a cudaMemLocation instead of a device number
#   (prefetch also takes a flags argument).
# Each edit is guarded by CUDART_VERSION, so the patched tree still builds with CUDA 12.
# Run as: cmake -P kokkos-4.6.01-cuda13.cmake (working directory: the Kokkos source tree).
set(_f "core/src/Cuda/Kokkos_Cuda_Instance.hpp")
file(READ "${_f}" _s)
if(_s MATCHES "GRANFLOW_CUDA13_PATCH")
  return()  # already applied
endif()

macro(_gf_replace old new)
  string(FIND "${_s}" "${old}" _at)
  if(_at EQUAL -1)
    message(FATAL_ERROR "kokkos-4.6.01-cuda13: text not found in ${_f}: ${old}")
  endif()
  string(REPLACE "${old}" "${new}" _s "${_s}")
endmacro()

_gf_replace("    return cudaGraphAddDependencies(graph, from, to, numDependencies);"
"#if CUDART_VERSION >= 13000  // GRANFLOW_CUDA13_PATCH
    return cudaGraphAddDependencies(graph, from, to, nullptr, numDependencies);
#else
    return cudaGraphAddDependencies(graph, from, to, numDependencies);
#endif")

_gf_replace("    return cudaMemAdvise(devPtr, count, advice, device);"
"#if CUDART_VERSION >= 13000
    cudaMemLocation loc;
    loc.type = device == cudaCpuDeviceId ? cudaMemLocationTypeHost : cudaMemLocationTypeDevice;
    loc.id   = device == cudaCpuDeviceId ? 0 : device;
    return cudaMemAdvise(devPtr, count, advice, loc);
#else
    return cudaMemAdvise(devPtr, count, advice, device);
#endif")

_gf_replace("    return cudaMemPrefetchAsync(devPtr, count, dstDevice,
                                get_input_stream(stream));"
"#if CUDART_VERSION >= 13000
    cudaMemLocation loc;
    loc.type = dstDevice == cudaCpuDeviceId ? cudaMemLocationTypeHost : cudaMemLocationTypeDevice;
    loc.id   = dstDevice == cudaCpuDeviceId ? 0 : dstDevice;
    return cudaMemPrefetchAsync(devPtr, count, loc, 0, get_input_stream(stream));
#else
    return cudaMemPrefetchAsync(devPtr, count, dstDevice,
                                get_input_stream(stream));
#endif")

file(WRITE "${_f}" "${_s}")
message(STATUS "kokkos-4.6.01-cuda13: patched ${_f}")
