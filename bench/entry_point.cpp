// main() of every benchmark binary: Google Benchmark's own (benchmark_main's), after the heap
// policy the tasc CLI runs with (tasc/core/heap_policy.hpp), so a benchmark times what a
// `tasc build-graph` over many frames sees, not glibc's trim-and-refault between iterations.
#include <benchmark/benchmark.h>

#include "tasc/core/heap_policy.hpp"

int main(int argc, char** argv) {
  tasc::keep_freed_heap_memory();
  benchmark::Initialize(&argc, argv);
  // In the report's context (console header and JSON), so a time is read with its heap policy.
  benchmark::AddCustomContext("heap_policy", tasc::to_string(tasc::heap_policy_in_effect()));
  benchmark::AddCustomContext("heap_huge_pages", tasc::to_string(tasc::huge_pages_in_effect()));
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
