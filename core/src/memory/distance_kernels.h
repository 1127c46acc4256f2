// Chi-squared kernels for the nearest-view scan: the hot loop of every Recognize. Chosen at run
// time: AVX2+FMA+F16C where the CPU has them (x86-64-v3: every x86 robot PC of the last decade),
// portable C++ elsewhere (ARM, old x86, sanitizer builds compare both).
#pragma once

#include <cstddef>
#include <cstdint>

namespace orthonet::kernels {

// 1/2 sum (p-q)^2 / (p+q) over n values; bins with p+q <= 0 (or NaN) contribute 0.
float ChiSquaredF32(const float* p, const float* q, std::size_t n);
// The same with q stored as IEEE half floats.
float ChiSquaredF16(const float* p, const std::uint16_t* q, std::size_t n);

// dst[i] = FloatToHalf(src[i]) (round to nearest even), F16C where the CPU has it.
void FloatsToHalves(const float* src, std::size_t n, std::uint16_t* dst);

// The portable versions, always available (tests compare the vector kernels against them).
float ChiSquaredF32Portable(const float* p, const float* q, std::size_t n);
float ChiSquaredF16Portable(const float* p, const std::uint16_t* q, std::size_t n);

// Whether the vector kernels are in use on this CPU.
bool VectorKernelsActive();

}  // namespace orthonet::kernels
