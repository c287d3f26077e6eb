#include "quadsim/controllers/boundary_layer.hpp"

#include <bit>
#include <cmath>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace quadsim {
namespace {

// tanh|x| = e / (e + 2) = 1 - 2 / (e + 2) with e = expm1(2|x|) (docs/performance.md §7):
//  - |x| is capped at 19.5, where 2 / (e + 2) < 2^-55 and tanh rounds to 1;
//  - expm1(y) = 2^k (1 + p) - 1 = 2^k p + (2^k - 1), with k = floor(y / ln 2),
//    r = y - k ln 2 in [0, ln 2) and p = expm1(r) = r + r^2 P(r), P the Taylor polynomial
//    of degree 14 (the first omitted term, r^17 / 17!, is below 2^-56 r). Every term is
//    positive: no cancellation (a nearest-integer k, r in [-ln2/2, ln2/2], loses up to
//    4 ulp);
//  - P by Estrin's scheme, a tree of depth four instead of Horner's chain of fourteen;
//  - from |x| = 0.55 down, the quotient e / (e + 2) keeps the digits 1 - 2 / (e + 2)
//    would lose.
constexpr double kCap = 19.5;
constexpr double kBranch = 0.55;
constexpr double kInvLn2 = 1.4426950408889634;
// ln 2 = kLn2Hi + kLn2Lo, kLn2Hi rounded to 32 significant bits: k kLn2Hi is exact.
constexpr double kLn2Hi = 0.6931471806019545;
constexpr double kLn2Lo = -4.2009150726810846e-11;
// b_i = 1/(i + 2)!, i = 0..14: the coefficients of P.
constexpr double kB[15] = {1.0 / 2.0,
                           1.0 / 6.0,
                           1.0 / 24.0,
                           1.0 / 120.0,
                           1.0 / 720.0,
                           1.0 / 5040.0,
                           1.0 / 40320.0,
                           1.0 / 362880.0,
                           1.0 / 3628800.0,
                           1.0 / 39916800.0,
                           1.0 / 479001600.0,
                           1.0 / 6227020800.0,
                           1.0 / 87178291200.0,
                           1.0 / 1307674368000.0,
                           1.0 / 20922789888000.0};
constexpr std::uint64_t kSignBit = 0x8000000000000000ULL;

// The operations the kernel needs beyond + - * /, for one double ...
struct Scalar {
  using V = double;
  static V broadcast(double c) { return c; }
  static V abs(V x) { return std::abs(x); }
  static V cap(V a) { return kCap < a ? kCap : a; }  // a NaN stays NaN
  // floor(v) for 0 <= v < 2^31, and 2^floor(v).
  static V floor(V v) { return std::trunc(v); }
  static V pow2(V k) { return std::bit_cast<double>(static_cast<std::uint64_t>(static_cast<int>(k) + 1023) << 52); }
  static V select_ge(V a, V limit, V if_ge, V otherwise) { return a >= limit ? if_ge : otherwise; }
  static V with_sign_of(V t, V x) {
    return std::bit_cast<double>(std::bit_cast<std::uint64_t>(t) | (std::bit_cast<std::uint64_t>(x) & kSignBit));
  }
};

// tanh(x) for a lane type L (double, or two SSE2 lanes): the same operations in the same
// order for every L, hence the same doubles.
template <class L>
typename L::V tanh_kernel(typename L::V x) {
  using V = typename L::V;
  const V a = L::cap(L::abs(x));
  const V y = a + a;
  const V kd = L::floor(y * L::broadcast(kInvLn2));
  const V r = (y - kd * L::broadcast(kLn2Hi)) - kd * L::broadcast(kLn2Lo);
  const V r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
  const auto b = [](int i) { return L::broadcast(kB[i]); };
  const V s0 = (b(0) + b(1) * r) + (b(2) + b(3) * r) * r2;
  const V s1 = (b(4) + b(5) * r) + (b(6) + b(7) * r) * r2;
  const V s2 = (b(8) + b(9) * r) + (b(10) + b(11) * r) * r2;
  const V s3 = (b(12) + b(13) * r) + b(14) * r2;
  const V poly = (s0 + s1 * r4) + (s2 + s3 * r4) * r8;
  const V p = r + r2 * poly;
  const V two_k = L::pow2(kd);
  const V e = two_k * p + (two_k - L::broadcast(1.0));
  const V d = e + L::broadcast(2.0);
  const V t = L::select_ge(a, L::broadcast(kBranch), L::broadcast(1.0) - L::broadcast(2.0) / d, e / d);
  return L::with_sign_of(t, x);
}

#if defined(__SSE2__)
// Two lanes of SSE2 (every x86-64 processor has it).
struct Pair {
  __m128d v;
  friend Pair operator+(Pair a, Pair b) { return {_mm_add_pd(a.v, b.v)}; }
  friend Pair operator-(Pair a, Pair b) { return {_mm_sub_pd(a.v, b.v)}; }
  friend Pair operator*(Pair a, Pair b) { return {_mm_mul_pd(a.v, b.v)}; }
  friend Pair operator/(Pair a, Pair b) { return {_mm_div_pd(a.v, b.v)}; }
};
struct Sse2 {
  using V = Pair;
  static __m128d sign() { return _mm_castsi128_pd(_mm_set1_epi64x(static_cast<long long>(kSignBit))); }
  static V broadcast(double c) { return {_mm_set1_pd(c)}; }
  static V abs(V x) { return {_mm_andnot_pd(sign(), x.v)}; }
  static V cap(V a) { return {_mm_min_pd(_mm_set1_pd(kCap), a.v)}; }  // minpd returns a NaN second operand
  static V floor(V v) { return {_mm_cvtepi32_pd(_mm_cvttpd_epi32(v.v))}; }
  static V pow2(V k) {
    const __m128i k64 = _mm_unpacklo_epi32(_mm_cvttpd_epi32(k.v), _mm_setzero_si128());
    return {_mm_castsi128_pd(_mm_slli_epi64(_mm_add_epi64(k64, _mm_set1_epi64x(1023)), 52))};
  }
  static V select_ge(V a, V limit, V if_ge, V otherwise) {
    const __m128d ge = _mm_cmpge_pd(a.v, limit.v);  // false for NaN
    return {_mm_or_pd(_mm_and_pd(ge, if_ge.v), _mm_andnot_pd(ge, otherwise.v))};
  }
  static V with_sign_of(V t, V x) { return {_mm_or_pd(t.v, _mm_and_pd(sign(), x.v))}; }
};
#endif

}  // namespace

double boundary_layer_tanh(double x) {
  if (std::isnan(x)) return x;  // (the kernel would convert NaN to an integer)
  return tanh_kernel<Scalar>(x);
}

#if defined(__SSE2__)
namespace {

// The kernel's value for a pair whose lanes are all 0 or beyond the cap (x itself, or
// +-1: the kernel's own results there, tested), or the kernel's.
Pair tanh_pair(__m128d x) {
  const __m128d a = Sse2::abs({x}).v;
  const __m128d zero = _mm_cmpeq_pd(a, _mm_setzero_pd());
  if (_mm_movemask_pd(_mm_or_pd(_mm_cmpge_pd(a, _mm_set1_pd(kCap)), zero)) == 3)
    return Sse2::with_sign_of({_mm_andnot_pd(zero, _mm_set1_pd(1.0))}, {x});
  return tanh_kernel<Sse2>({x});
}

}  // namespace
#endif

void boundary_layer_tanh(const std::array<double, 6>& x, std::array<double, 6>& y) {
#if defined(__SSE2__)
  // Three independent pairs: their dependency chains overlap in the processor. A pair of
  // saturated or zero channels (a state far from the surfaces, or at rest) skips the
  // kernel. The pair of y and z first and roll and pitch last, each stored when done:
  // U1, then Ux and Uy wait on z, x and y, and roll and pitch enter only U2 and U3
  // (docs/performance.md §12).
  _mm_storeu_pd(y.data() + 4, tanh_pair(_mm_loadu_pd(x.data() + 4)).v);
  _mm_storeu_pd(y.data() + 2, tanh_pair(_mm_loadu_pd(x.data() + 2)).v);
  _mm_storeu_pd(y.data(), tanh_pair(_mm_loadu_pd(x.data())).v);
#else
  for (int i = 0; i < 6; ++i) y[i] = boundary_layer_tanh(x[i]);
#endif
}

}  // namespace quadsim
