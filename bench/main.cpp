// mograd_bench: every kernel family's benchmarks, then the ratio of each mograd run to
// its reference measured in the same process.
//
// Naming scheme (bench::add_twins in bench.h):   <family>/<variant>/<case>/threads:<n>/real_time
//   family   one per benchmark file: gemm, elementwise, conv1d, autograd, lstm
//   variant  mograd | graph                     what mograd ships
//            raw_eigen | reference | no_graph   what it is measured against
//            eigen against openblas-* | blis-*  (blas: the GEMM inside matmul's blocks)
//   case     the problem size: gemm MxKxN ([M,K]·[K,N]), elementwise <op>_16M,
//            conv1d b<B>_t<T>_c<Cin>to<Cout>_k<K>, autograd chain<N>x4,
//            lstm b<B>_t<T>_c<in>_h<H>
// Counters (GFLOP, GB, frames, ops) are amounts per iteration reported as rates, which the
// console prints with a "/s"; per_op is the inverse, time per op.
// Twins are runs whose names are equal once the variant is taken out. The "Ratios" section
// divides the mograd (or graph) run's headline throughput by its twin's (> 1: mograd is
// faster), each side being the median of its repetitions.
//
// Flags are Google Benchmark's, with the defaults in kDefaultFlags for those not given:
// seven repetitions of 0.1 s, interleaved at random across all benchmarks, summarised by
// their median (the console table shows each benchmark's median and coefficient of
// variation; JSON, CSV and --benchmark_out keep every aggregate). --benchmark_format=json|csv
// switches the table's format; the Ratios section then goes to stderr so that stdout stays
// machine-readable.
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <fmt/format.h>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "bench/bench.h"

namespace {

// A shared VM's throughput wanders by 10-15 % within a second, so a single timed run per
// benchmark can put a ratio off by a third (0.7 for two identical GEMM calls was seen);
// medians of interleaved repetitions hold the ratios to a few percent.
constexpr std::pair<const char*, const char*> kDefaultFlags[] = {
    {"benchmark_min_time", "0.1"},
    {"benchmark_repetitions", "7"},
    {"benchmark_enable_random_interleaving", "true"},
    {"benchmark_display_aggregates_only", "true"},
};
// Ratios below this are marked: mograd's wrappers should cost well under 10 %.
constexpr double kSlowRatio = 0.9;

struct Family {
  const char* name;
  const char* counter;  // the rate counter that states its throughput
  const char* unit;
  bool per_op;  // report time per op (graph cost) rather than throughput
};
constexpr Family kFamilies[] = {
    {"gemm", "GFLOP", "GFLOP/s", false},
    {"elementwise", "GB", "GB/s", false},
    {"conv1d", "GFLOP", "GFLOP/s", false},
    {"autograd", "ops", "ns/op", true},
    {"lstm", "frames", "frames/s", false},
    {"blas", "GFLOP", "GFLOP/s", false},
};
constexpr std::pair<const char*, const char*> kTwins[] = {
    {"mograd", "raw_eigen"}, {"mograd", "reference"}, {"graph", "no_graph"},
    {"eigen", "openblas-serial"}, {"eigen", "openblas-pthread"}, {"eigen", "openblas-openmp"},
    {"eigen", "blis-openmp"}, {"eigen", "blis-pthread"}, {"eigen", "blis-serial"}};

// One benchmark configuration: its name split per the scheme, and its headline counter:
// per repetition, and the library's median aggregate when repetitions were asked for (with
// --benchmark_report_aggregates_only that is all the reporter sees).
struct Result {
  std::string family, variant, case_name, args;
  std::vector<double> repetitions;
  std::optional<double> median;
  double throughput() const;
};

const Family* family_of(const std::string& name) {
  for (const Family& f : kFamilies)
    if (name == f.name) return &f;
  return nullptr;
}

// Forwards runs to the reporter the flags ask for, keeping them for the ratios.
// Interleaved repetitions finish in random order, so the reports are held back and passed
// on in registration order (twins side by side) once everything has run. With `summarise`,
// aggregates other than the median and the coefficient of variation stay off the table.
class Collector : public benchmark::BenchmarkReporter {
 public:
  Collector(std::unique_ptr<benchmark::BenchmarkReporter> inner, bool summarise)
      : inner_(std::move(inner)), summarise_(summarise) {}

  bool ReportContext(const Context& context) override { return inner_->ReportContext(context); }
  void ReportRuns(const std::vector<Run>& runs) override {
    if (!runs.empty()) held_.push_back(runs);
  }
  void Finalize() override {
    auto order = [](const std::vector<Run>& r) { return std::pair(r[0].family_index, r[0].per_family_instance_index); };
    std::stable_sort(held_.begin(), held_.end(), [&](const auto& x, const auto& y) { return order(x) < order(y); });
    for (const std::vector<Run>& runs : held_) {
      std::vector<Run> shown;
      for (const Run& run : runs) {
        if (!run.error_occurred) keep(run);
        bool summary = run.run_type != Run::RT_Aggregate || run.aggregate_name == "median" || run.aggregate_name == "cv";
        if (summary || !summarise_) shown.push_back(run);
      }
      inner_->ReportRuns(shown);
    }
    inner_->Finalize();
  }

  const std::vector<Result>& results() const { return results_; }

 private:
  void keep(const Run& run) {
    const std::string& fn = run.run_name.function_name;
    std::size_t a = fn.find('/'), b = a == std::string::npos ? a : fn.find('/', a + 1);
    if (b == std::string::npos) return;  // not named by the scheme
    Result r{fn.substr(0, a), fn.substr(a + 1, b - a - 1), fn.substr(b + 1), run.run_name.args, {}, std::nullopt};
    const Family* f = family_of(r.family);
    auto counter = f ? run.counters.find(f->counter) : run.counters.end();
    if (counter == run.counters.end()) return;
    bool aggregate = run.run_type == Run::RT_Aggregate;
    if (aggregate && run.aggregate_name != "median") return;
    auto same = [&](const Result& o) {
      return o.family == r.family && o.variant == r.variant && o.case_name == r.case_name && o.args == r.args;
    };
    auto it = std::find_if(results_.begin(), results_.end(), same);
    if (it == results_.end()) it = results_.insert(results_.end(), std::move(r));
    if (aggregate) it->median = counter->second.value;
    else it->repetitions.push_back(counter->second.value);
  }

  std::unique_ptr<benchmark::BenchmarkReporter> inner_;
  bool summarise_;
  std::vector<std::vector<Run>> held_;
  std::vector<Result> results_;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double Result::throughput() const { return median ? *median : ::median(repetitions); }

void print_ratios(const std::vector<Result>& results, std::FILE* out) {
  struct Line {
    std::string label;
    const Family* family;
    const Result *fast, *reference;
  };
  std::vector<Line> lines;
  for (const Result& fast : results)
    for (auto [fast_variant, reference_variant] : kTwins) {
      if (fast.variant != fast_variant) continue;
      for (const Result& ref : results)
        if (ref.variant == reference_variant && ref.family == fast.family && ref.case_name == fast.case_name &&
            ref.args == fast.args)
          lines.push_back({fmt::format("{} {} {}", fast.family, fast.case_name, fast.args), family_of(fast.family), &fast, &ref});
    }
  if (lines.empty()) return;
  std::size_t width = 0;
  for (const Line& l : lines) width = std::max(width, l.label.size());

  fmt::print(out, "\nRatios (mograd / reference throughput, same run; > 1 means mograd is faster)\n");
  for (const Line& l : lines) {
    double fast = l.fast->throughput(), ref = l.reference->throughput();
    if (l.family->per_op) {
      double fast_ns = 1e9 / fast, ref_ns = 1e9 / ref;
      fmt::print(out, "{:<{}}  {} {:7.1f} ns/op  {} {:7.1f} ns/op  graph overhead {:7.1f} ns/op  ratio {:.2f}\n", l.label,
                 width, l.fast->variant, fast_ns, l.reference->variant, ref_ns, fast_ns - ref_ns, fast / ref);
    } else {
      fmt::print(out, "{:<{}}  {} {:7.1f} {}  {} {:7.1f} {}  ratio {:.2f}{}\n", l.label, width, l.fast->variant, fast,
                 l.family->unit, l.reference->variant, ref, l.family->unit, fast / ref,
                 fast / ref < kSlowRatio ? "  <- slower than the reference" : "");
    }
  }
}

// The value of --name=value, if given.
std::optional<std::string> flag(const std::vector<char*>& args, const char* name) {
  std::string prefix = fmt::format("--{}=", name);
  std::optional<std::string> value;
  for (const char* a : args)
    if (std::strncmp(a, prefix.c_str(), prefix.size()) == 0) value = a + prefix.size();
  return value;
}

bool truthy(const std::optional<std::string>& v, bool otherwise) {
  if (!v) return otherwise;
  return *v == "true" || *v == "yes" || *v == "1" || *v == "on";
}

// The reporter the flags ask for. Read before benchmark::Initialize, which removes the
// flags it knows from argv.
std::unique_ptr<benchmark::BenchmarkReporter> make_reporter(const std::vector<char*>& args) {
  const std::string format = flag(args, "benchmark_format").value_or("console");
  if (format == "json") return std::make_unique<benchmark::JSONReporter>();
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"  // CSV is deprecated upstream, still supported
  if (format == "csv") return std::make_unique<benchmark::CSVReporter>();
#pragma GCC diagnostic pop
  // Google Benchmark's own defaults: colour on a terminal ("auto"), counters inline.
  std::optional<std::string> color = flag(args, "benchmark_color");
  bool use_color = !color || *color == "auto" ? isatty(STDOUT_FILENO) != 0 : truthy(color, false);
  int options = (use_color ? benchmark::ConsoleReporter::OO_Color : 0) |
                (truthy(flag(args, "benchmark_counters_tabular"), false) ? benchmark::ConsoleReporter::OO_Tabular : 0);
  return std::make_unique<benchmark::ConsoleReporter>(static_cast<benchmark::ConsoleReporter::OutputOptions>(options));
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  std::vector<std::string> defaults;
  defaults.reserve(std::size(kDefaultFlags));  // args points into these strings
  for (auto [name, value] : kDefaultFlags)
    if (!flag(args, name)) args.push_back(defaults.emplace_back(fmt::format("--{}={}", name, value)).data());
  const bool console = flag(args, "benchmark_format").value_or("console") == "console";
  Collector collector(make_reporter(args), console);

  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;

  bench::register_gemm();
  bench::register_elementwise();
  bench::register_conv1d();
  bench::register_graph();
  bench::register_lstm();
  bench::register_stream();
  bench::register_packed_gemv();
  bench::register_blas();

  // Make the process multi-threaded before anything is timed. The first time a process
  // starts a second thread (here: the first 2-thread benchmark's OpenMP team), glibc and
  // libstdc++ leave their single-threaded fast paths for good: shared_ptr counts become
  // atomic and malloc takes its arena lock. Without this the single-threaded autograd
  // benchmark ran ~45 % faster under --benchmark_filter=autograd than after any 2-thread
  // benchmark, and interleaved repetitions mixed the two states. Multi-threaded is the
  // representative state: mograd uses every core unless told otherwise.
  std::thread([] {}).join();
  benchmark::RunSpecifiedBenchmarks(&collector);
  print_ratios(collector.results(), console ? stdout : stderr);
  benchmark::Shutdown();
  return 0;
}
