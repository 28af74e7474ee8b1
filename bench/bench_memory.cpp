// The memory system's bandwidth on one core, the floor the step's streams stand against
// (docs/performance.md, "The roofline"): the STREAM kernels of McCalpin ("Memory bandwidth and
// machine balance in current high performance computers", IEEE TCCA Newsletter, 1995) on
// arrays of doubles, one thread:
//   BM_StreamRead   s += a[i]             8 bytes per element (read only, as most of the step)
//   BM_StreamCopy   a[i] = b[i]           16 bytes per element
//   BM_StreamTriad  a[i] = b[i] + s c[i]  24 bytes per element
// The bytes are counted as STREAM counts them, what the kernel reads and writes (a store's line
// fill from memory, where the hardware makes one, is not counted: the step's bytes are counted
// the same way, bench_step's streamed_bytes). Reported as bytes_per_second. Argument: the bytes
// of all the kernel's arrays together; 1 MiB and 8 MiB fit the caches, 768 MiB is far beyond
// any last-level cache.
#include <benchmark/benchmark.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace {

/// Arrays of doubles filled (their pages touched) before timing.
std::vector<double> filled(std::size_t n, double v) { return std::vector<double>(n, v); }

void BM_StreamRead(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0)) / sizeof(double);
  const std::vector<double> a = filled(n, 1.0);
  benchmark::DoNotOptimize(a.data());  // escaped: each pass reads it again
  for (auto _ : state) {
    // 32 sums (four SIMD registers of 8), so that the loop waits on memory and not on an
    // addition's latency.
    double s[32] = {};
    for (std::size_t i = 0; i + 32 <= n; i += 32)
      for (std::size_t k = 0; k < 32; ++k) s[k] += a[i + k];
    double t = 0.0;
    for (const double v : s) t += v;
    benchmark::DoNotOptimize(t);
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(n * sizeof(double)));
}
void BM_StreamCopy(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0)) / (2 * sizeof(double));
  std::vector<double> a = filled(n, 0.0);
  const std::vector<double> b = filled(n, 1.0);
  benchmark::DoNotOptimize(a.data());
  benchmark::DoNotOptimize(b.data());
  for (auto _ : state) {
    double* __restrict pa = a.data();
    const double* __restrict pb = b.data();
    for (std::size_t i = 0; i < n; ++i) pa[i] = pb[i];
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(2 * n * sizeof(double)));
}
void BM_StreamTriad(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0)) / (3 * sizeof(double));
  std::vector<double> a = filled(n, 0.0);
  const std::vector<double> b = filled(n, 1.0), c = filled(n, 2.0);
  const double s = 0.5;
  benchmark::DoNotOptimize(a.data());
  benchmark::DoNotOptimize(b.data());
  benchmark::DoNotOptimize(c.data());
  for (auto _ : state) {
    double* __restrict pa = a.data();
    const double* __restrict pb = b.data();
    const double* __restrict pc = c.data();
    for (std::size_t i = 0; i < n; ++i) pa[i] = pb[i] + s * pc[i];
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(3 * n * sizeof(double)));
}

constexpr std::int64_t mib = 1 << 20;

}  // namespace

BENCHMARK(BM_StreamRead)->Arg(mib)->Arg(8 * mib)->Arg(768 * mib)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StreamCopy)->Arg(mib)->Arg(8 * mib)->Arg(768 * mib)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StreamTriad)->Arg(mib)->Arg(8 * mib)->Arg(768 * mib)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
