// Cost of the super-quadric support function's powers with the C library's scalar log2/exp2
// (what the engine calls) against vector lanes from SLEEF (2 lanes SSE2, 4 lanes AVX2) and
// Eigen's packet math, on the shape of one pair query: the stages of
// src/shape/superquadric.cpp's support_cores<2> (log2 of four ratios, exp2 of four scaled
// logarithms, log2 of two sums, exp2 of two scaled logarithms), one pair after another.
// Also prints each vector function's largest difference from the C library in ulp.
//
// Usage: build/wearstep_libm_lanes [pairs]   (built with -DWEARSTEP_BUILD_BENCH=ON where
// libsleef-dev is installed). Run it on a machine doing nothing else.
#include <sleef.h>

#include <immintrin.h>

#ifndef __AVX__
// sleef.h declares its 256-bit functions only when the whole file is compiled for AVX; this
// file is not (the other rows are the portable build's), so the four used here are declared.
extern "C" {
__m256d Sleef_log2d4_u10avx2(__m256d);
__m256d Sleef_log2d4_u35avx2(__m256d);
__m256d Sleef_exp2d4_u10avx2(__m256d);
__m256d Sleef_exp2d4_u35avx2(__m256d);
}
#endif

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

namespace {

// Exponents of two bodies (1/(m-1) and -1/m for m = 2.5 and 6).
constexpr double qm1_a = 1.0 / 1.5, qm1_b = 1.0 / 5.0, inv_m_a = -1.0 / 2.5, inv_m_b = -1.0 / 6.0;

double pairs_glibc(const std::vector<double>& r) {
  double acc = 0.0;
  const std::size_t n = r.size() / 4;
  for (std::size_t i = 0; i < n; ++i) {
    const double* p = &r[4 * i];
    double e[4];
    for (int k = 0; k < 4; ++k) e[k] = std::log2(p[k]);
    for (int k = 0; k < 4; ++k) e[k] = std::exp2((k < 2 ? qm1_a : qm1_b) * e[k]);
    const double s0 = 1.0 + e[0] * p[0] + e[1] * p[1], s1 = 1.0 + e[2] * p[2] + e[3] * p[3];
    const double l0 = std::log2(s0), l1 = std::log2(s1);
    acc += std::exp2(inv_m_a * l0) + std::exp2(inv_m_b * l1);
  }
  return acc;
}

template <bool U35>
double pairs_sse2(const std::vector<double>& r) {
  double acc = 0.0;
  const std::size_t n = r.size() / 4;
  const __m128d qa = _mm_set1_pd(qm1_a), qb = _mm_set1_pd(qm1_b), im = _mm_set_pd(inv_m_b, inv_m_a);
  for (std::size_t i = 0; i < n; ++i) {
    const double* p = &r[4 * i];
    const __m128d x0 = _mm_loadu_pd(p), x1 = _mm_loadu_pd(p + 2);
    const __m128d l0 = U35 ? Sleef_log2d2_u35sse2(x0) : Sleef_log2d2_u10sse2(x0);
    const __m128d l1 = U35 ? Sleef_log2d2_u35sse2(x1) : Sleef_log2d2_u10sse2(x1);
    const __m128d e0 = U35 ? Sleef_exp2d2_u35sse2(_mm_mul_pd(qa, l0)) : Sleef_exp2d2_u10sse2(_mm_mul_pd(qa, l0));
    const __m128d e1 = U35 ? Sleef_exp2d2_u35sse2(_mm_mul_pd(qb, l1)) : Sleef_exp2d2_u10sse2(_mm_mul_pd(qb, l1));
    alignas(16) double e[4];
    _mm_store_pd(e, e0);
    _mm_store_pd(e + 2, e1);
    const __m128d s = _mm_set_pd(1.0 + e[2] * p[2] + e[3] * p[3], 1.0 + e[0] * p[0] + e[1] * p[1]);
    const __m128d ls = U35 ? Sleef_log2d2_u35sse2(s) : Sleef_log2d2_u10sse2(s);
    const __m128d k = U35 ? Sleef_exp2d2_u35sse2(_mm_mul_pd(im, ls)) : Sleef_exp2d2_u10sse2(_mm_mul_pd(im, ls));
    alignas(16) double out[2];
    _mm_store_pd(out, k);
    acc += out[0] + out[1];
  }
  return acc;
}

template <bool U35>
__attribute__((target("avx2,fma"))) double pairs_avx2(const std::vector<double>& r) {
  double acc = 0.0;
  const std::size_t n = r.size() / 4;
  const __m256d q = _mm256_set_pd(qm1_b, qm1_b, qm1_a, qm1_a);
  const __m128d im = _mm_set_pd(inv_m_b, inv_m_a);
  for (std::size_t i = 0; i < n; ++i) {
    const double* p = &r[4 * i];
    const __m256d x = _mm256_loadu_pd(p);
    const __m256d l = U35 ? Sleef_log2d4_u35avx2(x) : Sleef_log2d4_u10avx2(x);
    const __m256d ev = U35 ? Sleef_exp2d4_u35avx2(_mm256_mul_pd(q, l)) : Sleef_exp2d4_u10avx2(_mm256_mul_pd(q, l));
    alignas(32) double e[4];
    _mm256_store_pd(e, ev);
    const __m128d s = _mm_set_pd(1.0 + e[2] * p[2] + e[3] * p[3], 1.0 + e[0] * p[0] + e[1] * p[1]);
    const __m128d ls = U35 ? Sleef_log2d2_u35avx2128(s) : Sleef_log2d2_u10avx2128(s);
    const __m128d k =
        U35 ? Sleef_exp2d2_u35avx2128(_mm_mul_pd(im, ls)) : Sleef_exp2d2_u10avx2128(_mm_mul_pd(im, ls));
    alignas(16) double out[2];
    _mm_store_pd(out, k);
    acc += out[0] + out[1];
  }
  return acc;
}

// Eigen's packet log/exp as compiled for this build (r^q = exp(q ln r): the same exponents).
double pairs_eigen(const std::vector<double>& r) {
  double acc = 0.0;
  const std::size_t n = r.size() / 4;
  const Eigen::Array4d q(qm1_a, qm1_a, qm1_b, qm1_b);
  const Eigen::Array2d im(inv_m_a, inv_m_b);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Array4d x = Eigen::Map<const Eigen::Array4d>(&r[4 * i]);
    const Eigen::Array4d e = (q * x.log()).exp();
    const Eigen::Array2d s(1.0 + e[0] * x[0] + e[1] * x[1], 1.0 + e[2] * x[2] + e[3] * x[3]);
    const Eigen::Array2d k = (im * s.log()).exp();
    acc += k[0] + k[1];
  }
  return acc;
}

double ulp_apart(double a, double b) {
  const double ulp = std::abs(std::nextafter(b, INFINITY) - b);
  return std::abs(a - b) / ulp;
}

// Best of 21 runs, in ns per pair query; printed against reference_ns (0: this is the reference).
template <class F>
double time_it(const char* name, F f, const std::vector<double>& r, double reference_ns) {
  double best = 1e30, sink = 0.0;
  for (int rep = 0; rep < 21; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    sink += f(r);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::min(best, s);
  }
  const double ns = best / static_cast<double>(r.size() / 4) * 1e9;
  std::printf("%-34s %7.1f ns per pair query   %5.2f of the C library   (checksum %.6e)\n", name, ns,
              reference_ns > 0.0 ? ns / reference_ns : 1.0, sink);
  return ns;
}

}  // namespace

int main(int argc, char** argv) {
  const long pairs = argc > 1 ? std::atol(argv[1]) : 65536;
  if (pairs < 1) {
    std::fprintf(stderr, "libm_lanes: the number of pairs must be at least 1 (got '%s')\n", argv[1]);
    return 2;
  }
  // Ratios |w_i| / max |w| of support directions: in (0, 1].
  std::vector<double> r(static_cast<std::size_t>(4 * pairs));
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.02, 1.0);
  for (double& v : r) v = u(rng);
  const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");

  std::printf("support-pair powers, %ld pair queries, best of 21 runs, one thread\n", pairs);
  const double ref_ns = time_it("C library log2/exp2 (the engine)", pairs_glibc, r, 0.0);
  time_it("SLEEF 2 lanes SSE2, 1.0 ulp", pairs_sse2<false>, r, ref_ns);
  time_it("SLEEF 2 lanes SSE2, 3.5 ulp", pairs_sse2<true>, r, ref_ns);
  if (avx2) {
    time_it("SLEEF 4 lanes AVX2, 1.0 ulp", pairs_avx2<false>, r, ref_ns);
    time_it("SLEEF 4 lanes AVX2, 3.5 ulp", pairs_avx2<true>, r, ref_ns);
  } else {
    std::printf("(no AVX2 and FMA on this processor: the 4-lane rows are left out)\n");
  }
  time_it("Eigen packet log/exp (this build)", pairs_eigen, r, ref_ns);

  // Largest differences from the C library over the inputs.
  double d_log = 0.0, d_exp = 0.0;
  for (std::size_t i = 0; i + 1 < r.size(); i += 2) {
    alignas(16) double out[2];
    _mm_store_pd(out, Sleef_log2d2_u10sse2(_mm_loadu_pd(&r[i])));
    for (int k = 0; k < 2; ++k) d_log = std::max(d_log, ulp_apart(out[k], std::log2(r[i + k])));
    _mm_store_pd(out, Sleef_exp2d2_u10sse2(_mm_mul_pd(_mm_set1_pd(-7.0), _mm_loadu_pd(&r[i]))));
    for (int k = 0; k < 2; ++k) d_exp = std::max(d_exp, ulp_apart(out[k], std::exp2(-7.0 * r[i + k])));
  }
  std::printf("SLEEF 1.0-ulp SSE2 against the C library: log2 %.0f ulp, exp2 %.0f ulp at most\n", d_log, d_exp);
  return 0;
}
