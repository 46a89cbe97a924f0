/// turtle_bench: turtle interpretation speed (targets in bench/README.md) for the default example tree
/// (ABOP Fig 2.6a) and million-segment plants (ABOP Fig 1.24a at n = 9: 1,953,125 segments;
/// Fig 2.6a at n = 20), and the query pass alone (the turtle moving, nothing built). Each string is
/// derived once, outside the timing; each iteration runs interpret() on it (one thread) and the
/// figures are modules and segments per second, with the user-mode and kernel CPU time of the
/// interpreting thread: the kernel's share is mostly the zeroing of the plant's fresh pages, which
/// varies widely from run to run on a shared VM, so the user-mode figure is the one to compare code
/// changes by.

#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <utility>

#include "lsystem/derive.h"
#include "lsystem/grammar.h"
#include "lsystem/lstring.h"
#include "lsystem/parse.h"
#include "turtle/plant.h"
#include "turtle/turtle.h"

namespace {

using sylva::lsys::Grammar;
using sylva::lsys::LString;

struct Workload {
    Grammar grammar;
    LString string;
};

// Parses `file` from the examples and derives it to `steps` (cached across benchmarks).
const Workload* workload(const std::string& file, int steps, benchmark::State& state) {
    static std::map<std::pair<std::string, int>, Workload> cache;
    auto key = std::make_pair(file, steps);
    auto it = cache.find(key);
    if (it != cache.end()) return &it->second;
    auto g = sylva::lsys::parseGrammarFile(std::string(SYLVA_EXAMPLES_DIR) + "/abop/" + file);
    if (!g.ok()) {
        state.SkipWithError(("cannot parse " + file).c_str());
        return nullptr;
    }
    sylva::lsys::DeriveOptions o;
    o.steps = steps;
    auto s = sylva::lsys::derive(*g.value, o);
    if (!s.ok()) {
        state.SkipWithError(("cannot derive " + file).c_str());
        return nullptr;
    }
    Workload w{std::move(*g.value), std::move(*s.value)};
    return &cache.emplace(key, std::move(w)).first->second;
}

struct Figure {
    size_t modules = 0;
    size_t segments = 0;
    double seconds = 0;      ///< mean wall time
    double userSeconds = 0;  ///< mean user-mode CPU time of the thread
    double sysSeconds = 0;   ///< mean kernel CPU time of the thread (page faults, zeroing)
};
std::map<std::string, Figure>& figures() {
    static std::map<std::string, Figure> f;
    return f;
}

/// User-mode and kernel CPU seconds of the calling thread.
std::pair<double, double> threadCpu() {
    rusage ru{};
    getrusage(RUSAGE_THREAD, &ru);
    auto sec = [](timeval t) {
        return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
    };
    return {sec(ru.ru_utime), sec(ru.ru_stime)};
}

void runInterpret(benchmark::State& state, const char* label, const std::string& file, int steps) {
    const Workload* w = workload(file, steps, state);
    if (w == nullptr) return;
    size_t segments = 0;
    double total = 0, user = 0, sys = 0;
    int64_t runs = 0;
    for (auto _ : state) {
        auto c0 = threadCpu();
        auto t0 = std::chrono::steady_clock::now();
        auto p = sylva::turtle::interpret(w->string, w->grammar);
        auto t1 = std::chrono::steady_clock::now();
        auto c1 = threadCpu();
        if (!p.ok()) {
            state.SkipWithError(p.diagnostics[0].message.c_str());
            return;
        }
        segments = p.value->skeleton.size();
        benchmark::DoNotOptimize(p.value->skeleton.parent.data());
        total += std::chrono::duration<double>(t1 - t0).count();
        user += c1.first - c0.first;
        sys += c1.second - c0.second;
        ++runs;
        state.PauseTiming();
        p = {};  // freeing the plant is not part of interpretation
        state.ResumeTiming();
    }
    double n = static_cast<double>(w->string.size());
    state.SetItemsProcessed(static_cast<int64_t>(w->string.size()) * runs);
    state.counters["modules"] = n;
    state.counters["segments"] = static_cast<double>(segments);
    state.counters["seg/s"] = benchmark::Counter(
        static_cast<double>(segments) * static_cast<double>(runs), benchmark::Counter::kIsRate);
    const double r = static_cast<double>(runs);
    figures()[label] = {w->string.size(), segments, total / r, user / r, sys / r};
}

void runQueryHook(benchmark::State& state, const char* label, const std::string& file, int steps) {
    const Workload* w = workload(file, steps, state);
    if (w == nullptr) return;
    LString s = w->string;
    auto hook = sylva::turtle::makeQueryHook(w->grammar);
    double total = 0, user = 0, sys = 0;
    int64_t runs = 0;
    for (auto _ : state) {
        auto c0 = threadCpu();
        auto t0 = std::chrono::steady_clock::now();
        hook(s, 0);
        auto t1 = std::chrono::steady_clock::now();
        auto c1 = threadCpu();
        total += std::chrono::duration<double>(t1 - t0).count();
        user += c1.first - c0.first;
        sys += c1.second - c0.second;
        ++runs;
    }
    state.SetItemsProcessed(static_cast<int64_t>(s.size()) * runs);
    state.counters["modules"] = static_cast<double>(s.size());
    const double r = static_cast<double>(runs);
    figures()[label] = {s.size(), 0, total / r, user / r, sys / r};
}

void BM_Interpret_Fig2_6a_n10(benchmark::State& s) {
    runInterpret(s, "interpret Fig 2.6a n=10", "fig2_6a.lsys", 10);
}
void BM_Interpret_Fig2_6a_n20(benchmark::State& s) {
    runInterpret(s, "interpret Fig 2.6a n=20", "fig2_6a.lsys", 20);
}
void BM_Interpret_Fig1_24a_n9(benchmark::State& s) {
    runInterpret(s, "interpret Fig 1.24a n=9", "fig1_24a.lsys", 9);
}
void BM_QueryPass_Fig1_24a_n9(benchmark::State& s) {
    runQueryHook(s, "query pass Fig 1.24a n=9", "fig1_24a.lsys", 9);
}
void BM_QueryPass_Fig2_6a_n20(benchmark::State& s) {
    runQueryHook(s, "query pass Fig 2.6a n=20", "fig2_6a.lsys", 20);
}

BENCHMARK(BM_Interpret_Fig2_6a_n10)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Interpret_Fig2_6a_n20)->Iterations(10)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Interpret_Fig1_24a_n9)->Iterations(10)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_QueryPass_Fig1_24a_n9)->Iterations(10)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_QueryPass_Fig2_6a_n20)->Iterations(10)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    std::printf("\nturtle (one thread; target: 20 M modules/s, a million segments in < 0.1 s)\n");
    std::printf("%-26s %9s %9s %8s %8s %8s %11s %8s %11s\n", "workload", "modules", "segments",
                "wall s", "user s", "sys s", "M modules/s", "M seg/s", "M mod/user-s");
    for (const auto& [label, f] : figures()) {
        double mps = static_cast<double>(f.modules) / f.seconds / 1e6;
        double sps = static_cast<double>(f.segments) / f.seconds / 1e6;
        double ups = f.userSeconds > 0 ? static_cast<double>(f.modules) / f.userSeconds / 1e6 : 0;
        std::printf("%-26s %9zu %9zu %8.4f %8.4f %8.4f %11.1f %8.1f %11.1f\n", label.c_str(),
                    f.modules, f.segments, f.seconds, f.userSeconds, f.sysSeconds, mps, sps, ups);
    }
    std::printf(
        "M modules/s and M seg/s per wall second; M mod/user-s per user-mode CPU second\n"
        "(getrusage has 1-4 ms resolution: the n=10 user figure is not meaningful)\n");
    return 0;
}
