// fvr bench: per-view time of the Fourier renderer against the spatial raysum, on the user's
// own volume or a phantom, with the machine and threads stated.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <sstream>

#include "commands.h"
#include "fvr/error.h"
#include "fvr/memory.h"
#include "fvr/percentile.h"
#include "fvr/raysum.h"
#include "fvr/renderer.h"
#include "fvr/spectrum.h"
#include "fvr/threads.h"
#include "fvr/view_sets.h"
#include "json_line.h"
#include "parse.h"
#include "spectrum_flags.h"
#ifdef FVR_HAVE_MPI
#include "distributed_render.h"
#include "fvr/mpi/distributed.h"
#include "mpi_session.h"
#endif

namespace fvr::cli {

namespace {

struct BenchArgs {
  SourceArgs source;
  int views = 100;
  int raysum_views = 5;
  std::string size;
  double pixel_spacing = 0;
  SpectrumArgs spectrum;
  std::string plan = "estimate";
  int threads = 0;
  unsigned seed = 1993;
  int level = 0;
  std::string filter;
  std::string depth_cue, shade;
  bool json = false;
  bool batch = false;
  bool hartley = false;
};

struct Stats {
  double median = 0, p10 = 0, p90 = 0;
};

Stats stats(const std::vector<double>& ms) {
  Stats s;
  if (ms.empty()) return s;
  const double q[3] = {0.5, 0.1, 0.9};
  const std::vector<double> p = percentiles(ms, q);
  s.median = p[0];
  s.p10 = p[1];
  s.p90 = p[2];
  return s;
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      return colon == std::string::npos ? line : line.substr(colon + 2);
    }
  return "unknown CPU";
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The timed views (random directions on the sphere, the image the largest side unless given)
// and their projection options, plain and lit.
struct TimedViews {
  std::vector<View> views;
  ProjectOptions plain, lit;
};

TimedViews timed_views(const BenchArgs& a, const VolumeGeometry& geom, int& width, int& height,
                       const Lighting& lighting) {
  if (width == 0)
    width = height = static_cast<int>(*std::max_element(geom.size.begin(), geom.size.end()));
  TimedViews t;
  ViewRequest request;
  request.width = width;
  request.height = height;
  request.pixel_spacing = a.pixel_spacing;
  t.views = random_views(a.views, a.seed, request, geom);
  if (a.level < 0 || a.level > 8) throw UsageError("--level: must be between 0 and 8");
  t.plain.level = a.level;
  if (!a.filter.empty()) t.plain.filter = parse_filter(a.filter, 1 / (8 * geom.min_spacing()));
  t.lit = t.plain;
  t.lit.lighting = lighting;
  return t;
}

// What one run measured, in one process or under mpiexec (ranks > 0).
struct BenchResult {
  std::string what, image, kernel, fftw_plan = "estimated";
  int threads = 1, ranks = 0;
  double pixel_spacing = 0, prepare_s = 0, fft2d_ms = 0;
  Stats fourier, lit, raysum, hartley;
  std::size_t raysum_views = 0;
  std::string lighting;
  double batch_views_per_s = 0, pipelined_views_per_s = 0;
  double hartley_prepare_s = 0, hartley_mb = 0;
  double peak_mb = 0, spectrum_mb = 0, volume_mb = 0;  // peak: the largest rank's
  double slab_mb = 0, reduced_mb_per_view = 0;         // under mpiexec
  std::array<std::int64_t, 3> padded{};
};

// The per-view times of `project(view)` over the views, the first view (which makes the 2-D
// plans) untimed before them; `before_each` runs untimed before each view (the ranks' barrier).
template <typename Project>
std::vector<double> time_views(const std::vector<View>& views, const Project& project,
                               Progress& progress, const char* stage,
                               const std::function<void()>& before_each = {}) {
  project(views[0]);
  std::vector<double> ms;
  for (const View& v : views) {
    if (before_each) before_each();
    const auto start = std::chrono::steady_clock::now();
    project(v);
    ms.push_back(ms_since(start));
    progress.update(stage, ms.size() / double(views.size()));
  }
  return ms;
}

// The spatial baseline on the first `count` views.
Stats raysum_times(const Volume& vol, const std::vector<View>& views, int count, int threads,
                   Progress& progress, std::size_t& timed) {
  std::vector<double> ms;
  for (int i = 0; i < std::min<int>(count, static_cast<int>(views.size())); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    raysum(vol, views[i], threads);
    ms.push_back(ms_since(t0));
    progress.update("raysum views", (i + 1.0) / count);
  }
  timed = ms.size();
  return stats(ms);
}

double ratio_of(double a, double b) {
  return a > 0 && b > 0 ? a / b : 0;
}

void print_json(const BenchResult& b, int views) {
  const Stats &f = b.fourier, &r = b.raysum, &l = b.lit;
  nlohmann::ordered_json j = {{"volume", b.what}, {"image", b.image}, {"kernel", b.kernel}};
  if (b.ranks > 0) j["ranks"] = b.ranks;
  j["threads"] = b.threads;
  j["cpu"] = cpu_model();
  j["views"] = views;
  j["prepare_s"] = rounded(b.prepare_s, 4);
  if (b.ranks == 0) j["fftw_plan"] = b.fftw_plan;
  j["fourier_ms_median"] = rounded(f.median, 4);
  j["fourier_ms_p10"] = rounded(f.p10, 4);
  j["fourier_ms_p90"] = rounded(f.p90, 4);
  j["raysum_views"] = b.raysum_views;
  j["raysum_ms_median"] = rounded(r.median, 3);
  j["raysum_ms_p10"] = rounded(r.p10, 3);
  j["raysum_ms_p90"] = rounded(r.p90, 3);
  j["ratio"] = rounded(ratio_of(r.median, f.median), 2);
  j["fft2d_ms_median"] = rounded(b.fft2d_ms, 4);
  j["fft2d_ratio"] = rounded(ratio_of(f.median, b.fft2d_ms), 2);
  j["views_per_s"] = rounded(1e3 / f.median, 1);
  j["batch_views_per_s"] = rounded(b.batch_views_per_s, 1);
  if (b.ranks > 0) {
    j["pipelined_views_per_s"] = rounded(b.pipelined_views_per_s, 1);
    j["slab_mb_max"] = rounded(b.slab_mb, 1);
    j["reduced_mb_per_view"] = rounded(b.reduced_mb_per_view, 3);
    j["peak_rss_mb_max"] = rounded(b.peak_mb, 1);
  } else {
    j["peak_rss_mb"] = rounded(b.peak_mb, 1);
    j["spectrum_mb"] = rounded(b.spectrum_mb, 1);
    j["volume_mb"] = rounded(b.volume_mb, 1);
    j["hartley_prepare_s"] = rounded(b.hartley_prepare_s, 4);
    j["hartley_ms_median"] = rounded(b.hartley.median, 4);
    j["hartley_spectrum_mb"] = rounded(b.hartley_mb, 1);
  }
  j["lighting"] = b.lighting;
  j["lit_ms_median"] = rounded(l.median, 4);
  j["lit_ratio"] = rounded(ratio_of(l.median, f.median), 3);
  std::printf("%s\n", json_line(j).c_str());
}

void print_text(const BenchResult& b, const BenchArgs& a) {
  const Stats &f = b.fourier, &r = b.raysum, &l = b.lit, &h = b.hartley;
  if (b.ranks > 0)
    std::printf("machine      %s, %d ranks of %d threads\n", cpu_model().c_str(), b.ranks,
                b.threads);
  else
    std::printf("machine      %s, %d threads\n", cpu_model().c_str(), b.threads);
  std::printf("volume       %s\n", b.what.c_str());
  std::printf("image        %s, pixel %g\n", b.image.c_str(), b.pixel_spacing);
  if (b.ranks > 0) {
    std::printf("kernel       %s\n", b.kernel.c_str());
    std::printf("prepare      %.3f s (split, distributed 3-D transform, exchanges)\n", b.prepare_s);
  } else {
    std::printf("kernel       %s (padded %lldx%lldx%lld)\n", b.kernel.c_str(),
                static_cast<long long>(b.padded[0]), static_cast<long long>(b.padded[1]),
                static_cast<long long>(b.padded[2]));
    std::printf("prepare      %.3f s (3-D transform plan: %s)\n", b.prepare_s, b.fftw_plan.c_str());
  }
  std::printf("fourier      median %.3f ms  p10 %.3f  p90 %.3f  (%d views)  %.1f views/s\n",
              f.median, f.p10, f.p90, a.views, 1e3 / f.median);
  std::printf("fft 2-D      median %.3f ms (FFTW's %s inverse alone): a view takes %.1fx that\n",
              b.fft2d_ms, b.image.c_str(), ratio_of(f.median, b.fft2d_ms));
  if (a.hartley)
    std::printf(
        "hartley      median %.3f ms  p10 %.3f  p90 %.3f  prepare %.3f s  spectrum %.0f MiB\n",
        h.median, h.p10, h.p90, b.hartley_prepare_s, b.hartley_mb);
  if (l.median > 0)
    std::printf("lit          median %.3f ms  p10 %.3f  p90 %.3f  (%s): %.2fx the plain view\n",
                l.median, l.p10, l.p90, b.lighting.c_str(), l.median / f.median);
  if (b.raysum_views > 0)
    std::printf("raysum       median %.1f ms  p10 %.1f  p90 %.1f  (%zu views%s)\n", r.median, r.p10,
                r.p90, b.raysum_views, b.ranks > 0 ? ", rank 0" : "");
  if (r.median > 0) std::printf("ratio        %.1fx faster than raysum\n", r.median / f.median);
  if (a.batch && b.ranks > 0)
    std::printf("batch        %.1f views/s, %.1f with pipelined reductions (%d views)\n",
                b.batch_views_per_s, b.pipelined_views_per_s, a.views);
  else if (a.batch)
    std::printf("batch        %.1f views/s (%d views)\n", b.batch_views_per_s, a.views);
  if (b.ranks > 0)
    std::printf(
        "memory       slab %.0f MiB per rank at most, %.2f MiB reduced per view, largest "
        "process %.0f MiB\n",
        b.slab_mb, b.reduced_mb_per_view, b.peak_mb);
  else
    std::printf("memory       peak %.0f MiB (spectrum %.0f MiB, volume %.0f MiB)\n", b.peak_mb,
                b.spectrum_mb, b.volume_mb);
}

// What one process measures: the spectrum's prepare and views (plain, lit, batch, Hartley),
// FFTW's 2-D yardstick and the raysum.
BenchResult bench_local(const BenchArgs& a, const SpectrumOptions& opt, int width, int height,
                        const Lighting& lighting, Progress& progress) {
  BenchResult b;
  const Volume vol = load_volume(a.source, progress, &b.what);
  b.threads = a.threads > 0 ? a.threads : hardware_threads();
  const TimedViews timed = timed_views(a, vol.geometry(), width, height, lighting);
  const std::vector<View>& views = timed.views;
  // Preprocessing, and how the 3-D transform was planned: from the cache's wisdom, measured
  // now, or estimated
  const FftwPlanCounts plans_before = fftw_plan_counts();
  auto t0 = std::chrono::steady_clock::now();
  const Spectrum spectrum(vol, opt);
  b.prepare_s = ms_since(t0) / 1e3;
  const FftwPlanCounts plans_after = fftw_plan_counts();
  b.fftw_plan = plans_after.from_wisdom > plans_before.from_wisdom ? "wisdom"
                : plans_after.measured > plans_before.measured     ? "measured"
                                                                   : "estimated";
  const auto on = [](const Spectrum& sp, const ProjectOptions& po) {
    return [&sp, &po](const View& v) { sp.project(v, po); };
  };
  b.fourier = stats(time_views(views, on(spectrum, timed.plain), progress, "fourier views"));
  if (timed.lit.lighting.active())
    b.lit = stats(time_views(views, on(spectrum, timed.lit), progress, "lit views"));
  if (a.batch) {  // the orbit path, each image handed on and dropped as it is done
    t0 = std::chrono::steady_clock::now();
    spectrum.project(
        views, [](std::size_t, Image&&) {}, timed.plain);
    b.batch_views_per_s = views.size() / (ms_since(t0) / 1e3);
  }
  if (a.hartley) {  // the Hartley path on the same views
    SpectrumOptions ho = opt;
    ho.transform = Transform::hartley;
    t0 = std::chrono::steady_clock::now();
    const Spectrum hs(vol, ho);
    b.hartley_prepare_s = ms_since(t0) / 1e3;
    b.hartley_mb = hs.bytes() / 1048576.0;
    b.hartley = stats(time_views(views, on(hs, timed.plain), progress, "hartley views"));
  }
  b.fft2d_ms = inverse_fft_2d_ms(width, height, spectrum.settings().precision, b.threads, a.views);
  b.raysum = raysum_times(vol, views, a.raysum_views, b.threads, progress, b.raysum_views);
  b.kernel = describe_settings(spectrum);
  b.image = std::to_string(width) + "x" + std::to_string(height);
  b.pixel_spacing = views[0].pixel_spacing;
  b.lighting = timed.lit.lighting.describe();
  b.peak_mb = peak_rss() / 1048576.0;
  b.spectrum_mb = spectrum.bytes() / 1048576.0;
  b.volume_mb = vol.voxel_count() * 4.0 / 1048576.0;
  b.padded = spectrum.padded_size();
  return b;
}

#ifdef FVR_HAVE_MPI
// Under mpiexec: the distributed spectrum's prepare and per-view times (rank 0's clock, the
// ranks started together for each view), the batch path with its pipelined reductions, the
// slab and reduced bytes per rank; beside them on rank 0 FFTW's inverse 2-D transform and the
// raysum of the whole volume on as many threads as one rank has. The result is rank 0's.
BenchResult bench_distributed(const BenchArgs& a, SpectrumOptions opt, int width, int height,
                              const Lighting& lighting, Progress& progress) {
  if (a.hartley) throw UsageError("--hartley runs on one process; not under mpiexec");
  if (opt.measure_plans) throw UsageError("--plan measure runs on one process; not under mpiexec");
  BenchResult b;
  const bool root = mpi_rank() == 0;
  if (opt.threads <= 0) opt.threads = mpi_default_threads();
  b.threads = opt.threads;
  std::optional<Volume> vol;
  collective(MPI_COMM_WORLD, [&] {
    if (root) vol = load_volume(a.source, progress, &b.what);
  });
  MPI_Barrier(MPI_COMM_WORLD);
  auto t0 = std::chrono::steady_clock::now();
  VolumeSlab slab = split_volume(vol ? &*vol : nullptr, opt);
  const DistributedSpectrum spectrum(MPI_COMM_WORLD, slab, opt);
  std::vector<float>().swap(slab.data);  // the spectrum holds the voxels now
  MPI_Barrier(MPI_COMM_WORLD);
  b.prepare_s = ms_since(t0) / 1e3;
  const TimedViews timed = timed_views(a, slab.geometry, width, height, lighting);
  const std::vector<View>& views = timed.views;
  const auto on = [&spectrum](const ProjectOptions& po) {
    return [&spectrum, &po](const View& v) { spectrum.project(v, po); };
  };
  const auto barrier = [] { MPI_Barrier(MPI_COMM_WORLD); };
  const std::size_t rendered_before = spectrum.views_rendered();
  const double sent_before = spectrum.sent_bytes();
  b.fourier = stats(time_views(views, on(timed.plain), progress, "fourier views", barrier));
  b.reduced_mb_per_view = (spectrum.sent_bytes() - sent_before) /
                          std::max<double>(1, double(spectrum.views_rendered() - rendered_before)) /
                          1048576.0;
  if (timed.lit.lighting.active())
    b.lit = stats(time_views(views, on(timed.lit), progress, "lit views", barrier));
  // The batch path with each reduction ended before the next view, and pipelined
  const auto time_batch = [&](bool pipelined) {
    MPI_Barrier(MPI_COMM_WORLD);
    t0 = std::chrono::steady_clock::now();
    spectrum.project(
        views, [](std::size_t, Image&&, const ProjectStats&) {}, timed.plain, pipelined);
    MPI_Barrier(MPI_COMM_WORLD);
    return views.size() / (ms_since(t0) / 1e3);
  };
  if (a.batch) {
    b.batch_views_per_s = time_batch(false);
    b.pipelined_views_per_s = time_batch(true);
  }
  // Rank 0's yardsticks, the whole volume on one rank's threads
  collective(MPI_COMM_WORLD, [&] {
    if (!root) return;
    b.fft2d_ms =
        inverse_fft_2d_ms(width, height, spectrum.settings().precision, opt.threads, a.views);
    b.raysum = raysum_times(*vol, views, a.raysum_views, opt.threads, progress, b.raysum_views);
  });
  b.peak_mb = peak_rss() / 1048576.0;
  MPI_Allreduce(MPI_IN_PLACE, &b.peak_mb, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  b.ranks = spectrum.ranks();
  b.kernel = describe_settings(spectrum.settings(), spectrum.kernel());
  b.image = std::to_string(width) + "x" + std::to_string(height);
  b.pixel_spacing = views[0].pixel_spacing;
  b.lighting = timed.lit.lighting.describe();
  b.slab_mb = spectrum.max_bytes() / 1048576.0;
  return b;
}
#endif

void run(const BenchArgs& a) {
  // Validate, then load
  if (a.views < 1) throw UsageError("--views: must be at least 1");
  if (a.raysum_views < 0) throw UsageError("--raysum-views: must be 0 or more");
  if (!(a.pixel_spacing >= 0) || !std::isfinite(a.pixel_spacing))
    throw UsageError("--pixel-spacing: must be positive");
  SpectrumOptions opt = spectrum_options(a.spectrum, a.threads);
  opt.measure_plans = a.plan == "measure";
  int width = 0, height = 0;
  if (!a.size.empty()) std::tie(width, height) = parse_size(a.size, "--size");
  const Lighting lighting = parse_lighting(a.depth_cue, a.shade);  // before any reading
  if (a.level < 0 || a.level > 8) throw UsageError("--level: must be between 0 and 8");
  if (!a.filter.empty()) parse_filter(a.filter, 1);  // its text, before any reading
  bool writes = true;
#ifdef FVR_HAVE_MPI
  if (mpi_launched()) writes = mpi_rank() == 0;
#endif
  Progress progress(a.json || !writes);
  std::optional<BenchResult> result;
#ifdef FVR_HAVE_MPI
  if (mpi_launched()) result = bench_distributed(a, opt, width, height, lighting, progress);
#endif
  if (!result) result = bench_local(a, opt, width, height, lighting, progress);
  if (!writes) return;
  if (a.json) {
    print_json(*result, a.views);
    return;
  }
  progress.summary("benchmark done");
  print_text(*result, a);
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  auto* cmd = app.add_subcommand("bench", "Time the renderer against the raysum baseline");
  add_source_options(*cmd, args->source);
  cmd->add_option("--views", args->views, "Random view directions to time")->capture_default_str();
  cmd->add_option("--raysum-views", args->raysum_views, "Views for the raysum baseline")
      ->capture_default_str();
  cmd->add_option("--size", args->size, "Image size WxH (default: the largest side, square)");
  cmd->add_option("--pixel-spacing", args->pixel_spacing,
                  "Pixel size in world units (default: the smallest voxel spacing)");
  add_spectrum_flags(*cmd, args->spectrum);
  cmd->add_option("--threads", args->threads, "Threads (default: all cores)");
  cmd->add_option("--plan", args->plan,
                  "estimate (default) or measure the 3-D transform's FFTW plan (as render)")
      ->check(CLI::IsMember({"estimate", "measure"}));
  cmd->add_option("--seed", args->seed, "Seed of the random directions")->capture_default_str();
  cmd->add_option("--level", args->level, "Progressive refinement level of the timed views");
  cmd->add_option("--filter", args->filter, "Frequency-domain filter of the timed views");
  cmd->add_option("--depth-cue", args->depth_cue, "Also time depth-cued views (K, as render)");
  cmd->add_option("--shade", args->shade, "Also time shaded views (LX,LY,LZ[,AMBIENT], as render)");
  cmd->add_flag("--json", args->json, "Print one JSON object");
  cmd->add_flag("--batch", args->batch, "Also time the batch path (as --orbit uses it)");
  cmd->add_flag("--hartley", args->hartley, "Also time the Hartley path on the same views");
  cmd->callback([args] { run(*args); });
}

}  // namespace fvr::cli
