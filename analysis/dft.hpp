#pragma once
// The discrete Fourier transform of any length n in O(n log n), whatever the factors of n
// (docs/model.md §10): Bluestein's algorithm writes the DFT as a convolution with the chirp
// exp(i pi k^2 / n), which FFTs of a power of two, m >= 2n - 1, compute. A mixed-radix FFT
// alone costs O(n p) for a prime factor p of n (a prime count of samples: O(n^2)), so a
// run's spectral metrics would cost more or less with the factors of its sample count.

#include <complex>
#include <cstddef>
#include <span>

namespace quadsim {

// out[k] = sum_j in[j] exp(-2 pi i j k / n), n = in.size() = out.size() >= 1. The chirp
// and its transform are made once per n and thread (a thread_local cache).
void dft(std::span<const std::complex<double>> in, std::span<std::complex<double>> out);

}  // namespace quadsim
