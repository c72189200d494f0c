// fvr bench: per-view time of the Fourier renderer against the spatial raysum, on the user's
// own volume or a phantom, with the machine and threads stated.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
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

#ifdef FVR_HAVE_MPI
// fvr bench under mpiexec: the distributed spectrum's prepare and per-view times (rank 0's
// clock, the ranks started together for each view), the batch path with its pipelined
// reductions, the slab and reduced bytes per rank; beside them on rank 0 FFTW's inverse 2-D
// transform and the raysum of the whole volume on as many threads as one rank has.
void bench_distributed(const BenchArgs& a, SpectrumOptions opt, int width, int height,
                       const Lighting& lighting, Progress& progress) {
  if (a.hartley) throw UsageError("--hartley runs on one process; not under mpiexec");
  if (opt.measure_plans) throw UsageError("--plan measure runs on one process; not under mpiexec");
  const bool root = mpi_rank() == 0;
  if (opt.threads <= 0) opt.threads = mpi_default_threads();
  std::optional<Volume> vol;
  std::string what;
  collective(MPI_COMM_WORLD, [&] {
    if (root) vol = load_volume(a.source, progress, &what);
  });
  MPI_Barrier(MPI_COMM_WORLD);
  auto t0 = std::chrono::steady_clock::now();
  VolumeSlab slab = split_volume(vol ? &*vol : nullptr, opt);
  const DistributedSpectrum spectrum(MPI_COMM_WORLD, slab, opt);
  std::vector<float>().swap(slab.data);  // the spectrum holds the voxels now
  MPI_Barrier(MPI_COMM_WORLD);
  const double prepare_s = ms_since(t0) / 1e3;
  const TimedViews timed = timed_views(a, slab.geometry, width, height, lighting);
  const std::vector<View>& views = timed.views;
  const ProjectOptions &project = timed.plain, &lit = timed.lit;
  const auto time_views = [&](const ProjectOptions& po, const char* stage) {
    spectrum.project(views[0], po);
    std::vector<double> ms;
    for (const View& v : views) {
      MPI_Barrier(MPI_COMM_WORLD);
      const auto start = std::chrono::steady_clock::now();
      spectrum.project(v, po);
      ms.push_back(ms_since(start));
      progress.update(stage, ms.size() / double(views.size()));
    }
    return ms;
  };
  const std::size_t rendered_before = spectrum.views_rendered();
  const double sent_before = spectrum.sent_bytes();
  const Stats f = stats(time_views(project, "fourier views"));
  const double reduced_per_view =
      (spectrum.sent_bytes() - sent_before) /
      std::max<double>(1, double(spectrum.views_rendered() - rendered_before));
  const Stats l = lit.lighting.active() ? stats(time_views(lit, "lit views")) : Stats{};
  // The batch path with each reduction ended before the next view, and pipelined
  double batch_views_per_s = 0, pipelined_views_per_s = 0;
  const auto time_batch = [&](bool pipelined) {
    MPI_Barrier(MPI_COMM_WORLD);
    t0 = std::chrono::steady_clock::now();
    spectrum.project(
        views, [](std::size_t, Image&&, const ProjectStats&) {}, project, pipelined);
    MPI_Barrier(MPI_COMM_WORLD);
    return views.size() / (ms_since(t0) / 1e3);
  };
  if (a.batch) {
    batch_views_per_s = time_batch(false);
    pipelined_views_per_s = time_batch(true);
  }
  // Rank 0's yardsticks, the whole volume on one rank's threads
  double fft2d_ms = 0;
  std::vector<double> raysum_ms;
  collective(MPI_COMM_WORLD, [&] {
    if (!root) return;
    fft2d_ms =
        inverse_fft_2d_ms(width, height, spectrum.settings().precision, opt.threads, a.views);
    for (int i = 0; i < std::min<int>(a.raysum_views, static_cast<int>(views.size())); ++i) {
      t0 = std::chrono::steady_clock::now();
      raysum(*vol, views[i], opt.threads);
      raysum_ms.push_back(ms_since(t0));
      progress.update("raysum views", (i + 1.0) / a.raysum_views);
    }
  });
  double peak_mb = peak_rss() / 1048576.0;
  MPI_Allreduce(MPI_IN_PLACE, &peak_mb, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  if (!root) return;
  const Stats r = stats(raysum_ms);
  const double ratio = r.median > 0 ? r.median / f.median : 0;
  const std::string kernel = describe_settings(spectrum.settings(), spectrum.kernel());
  const std::string image = std::to_string(width) + "x" + std::to_string(height);
  const double slab_mb = spectrum.max_bytes() / 1048576.0;
  if (a.json) {
    const nlohmann::ordered_json j = {
        {"volume", what},
        {"image", image},
        {"kernel", kernel},
        {"ranks", spectrum.ranks()},
        {"threads", opt.threads},
        {"cpu", cpu_model()},
        {"views", a.views},
        {"prepare_s", rounded(prepare_s, 4)},
        {"fourier_ms_median", rounded(f.median, 4)},
        {"fourier_ms_p10", rounded(f.p10, 4)},
        {"fourier_ms_p90", rounded(f.p90, 4)},
        {"raysum_views", raysum_ms.size()},
        {"raysum_ms_median", rounded(r.median, 3)},
        {"ratio", rounded(ratio, 2)},
        {"fft2d_ms_median", rounded(fft2d_ms, 4)},
        {"fft2d_ratio", rounded(fft2d_ms > 0 ? f.median / fft2d_ms : 0, 2)},
        {"views_per_s", rounded(1e3 / f.median, 1)},
        {"batch_views_per_s", rounded(batch_views_per_s, 1)},
        {"pipelined_views_per_s", rounded(pipelined_views_per_s, 1)},
        {"slab_mb_max", rounded(slab_mb, 1)},
        {"reduced_mb_per_view", rounded(reduced_per_view / 1048576.0, 3)},
        {"peak_rss_mb_max", rounded(peak_mb, 1)},
        {"lighting", lit.lighting.describe()},
        {"lit_ms_median", rounded(l.median, 4)},
        {"lit_ratio", rounded(l.median > 0 ? l.median / f.median : 0, 3)}};
    std::printf("%s\n", json_line(j).c_str());
    return;
  }
  progress.summary("benchmark done");
  std::printf("machine      %s, %d ranks of %d threads\n", cpu_model().c_str(), spectrum.ranks(),
              opt.threads);
  std::printf("volume       %s\n", what.c_str());
  std::printf("image        %s, pixel %g\n", image.c_str(), views[0].pixel_spacing);
  std::printf("kernel       %s\n", kernel.c_str());
  std::printf("prepare      %.3f s (split, distributed 3-D transform, exchanges)\n", prepare_s);
  std::printf("fourier      median %.3f ms  p10 %.3f  p90 %.3f  (%d views)  %.1f views/s\n",
              f.median, f.p10, f.p90, a.views, 1e3 / f.median);
  std::printf("fft 2-D      median %.3f ms (FFTW's %s inverse alone): a view takes %.1fx that\n",
              fft2d_ms, image.c_str(), f.median / fft2d_ms);
  if (lit.lighting.active())
    std::printf("lit          median %.3f ms (%s): %.2fx the plain view\n", l.median,
                lit.lighting.describe().c_str(), l.median / f.median);
  if (!raysum_ms.empty())
    std::printf("raysum       median %.1f ms (%zu views, rank 0)\n", r.median, raysum_ms.size());
  if (ratio > 0) std::printf("ratio        %.1fx faster than raysum\n", ratio);
  if (a.batch)
    std::printf("batch        %.1f views/s, %.1f with pipelined reductions (%d views)\n",
                batch_views_per_s, pipelined_views_per_s, a.views);
  std::printf(
      "memory       slab %.0f MiB per rank at most, %.2f MiB reduced per view, largest "
      "process %.0f MiB\n",
      slab_mb, reduced_per_view / 1048576.0, peak_mb);
}
#endif

void run(const BenchArgs& a) {
  // Validate, then load
  if (a.views < 1) throw UsageError("--views: must be at least 1");
  if (a.raysum_views < 0) throw UsageError("--raysum-views: must be 0 or more");
  check_threads(a.threads);
  if (!(a.pixel_spacing >= 0) || !std::isfinite(a.pixel_spacing))
    throw UsageError("--pixel-spacing: must be positive");
  SpectrumOptions opt = spectrum_options(a.spectrum, a.threads);
  opt.measure_plans = a.plan == "measure";
  int width = 0, height = 0;
  if (!a.size.empty()) std::tie(width, height) = parse_size(a.size, "--size");
  const Lighting lighting = parse_lighting(a.depth_cue, a.shade);  // before any reading
  if (a.level < 0 || a.level > 8) throw UsageError("--level: must be between 0 and 8");
  if (!a.filter.empty()) parse_filter(a.filter, 1);  // its text, before any reading
#ifdef FVR_HAVE_MPI
  if (mpi_launched()) {
    Progress progress(a.json || mpi_rank() != 0);
    bench_distributed(a, opt, width, height, lighting, progress);
    return;
  }
#endif
  Progress progress(a.json);
  std::string what;
  const Volume vol = load_volume(a.source, progress, &what);
  const VolumeGeometry& geom = vol.geometry();
  const int threads = a.threads > 0 ? a.threads : hardware_threads();
  const TimedViews timed = timed_views(a, geom, width, height, lighting);
  const std::vector<View>& views = timed.views;
  const ProjectOptions &project = timed.plain, &lit = timed.lit;

  // Preprocessing
  const FftwPlanCounts plans_before = fftw_plan_counts();
  auto t0 = std::chrono::steady_clock::now();
  const Spectrum spectrum(vol, opt);
  const double prepare_s = ms_since(t0) / 1e3;
  const FftwPlanCounts plans_after = fftw_plan_counts();
  // How the 3-D transform was planned: from the cache's wisdom, measured now, or estimated
  const std::string fftw_plan = plans_after.from_wisdom > plans_before.from_wisdom ? "wisdom"
                                : plans_after.measured > plans_before.measured     ? "measured"
                                                                                   : "estimated";

  // Per-view times, one view at a time with all threads (the first view, which makes the 2-D
  // plan, untimed)
  const auto time_views = [&](const Spectrum& sp, const ProjectOptions& po, const char* what) {
    sp.project(views[0], po);
    std::vector<double> ms;
    for (const View& v : views) {
      const auto start = std::chrono::steady_clock::now();
      sp.project(v, po);
      ms.push_back(ms_since(start));
      progress.update(what, ms.size() / double(views.size()));
    }
    return ms;
  };
  const std::vector<double> fourier_ms = time_views(spectrum, project, "fourier views");
  // The lit views (depth cueing, shading) on the same views, beside the plain ones
  const Stats l = lit.lighting.active() ? stats(time_views(spectrum, lit, "lit views")) : Stats{};
  // Batch throughput: the orbit path, each image handed on and dropped as it is done
  double batch_views_per_s = 0;
  if (a.batch) {
    t0 = std::chrono::steady_clock::now();
    spectrum.project(
        views, [](std::size_t, Image&&) {}, project);
    batch_views_per_s = views.size() / (ms_since(t0) / 1e3);
  }
  // The Hartley path on the same views, beside the Fourier one
  Stats h;
  double hartley_prepare_s = 0, hartley_mb = 0;
  if (a.hartley) {
    SpectrumOptions ho = opt;
    ho.transform = Transform::hartley;
    t0 = std::chrono::steady_clock::now();
    const Spectrum hs(vol, ho);
    hartley_prepare_s = ms_since(t0) / 1e3;
    hartley_mb = hs.bytes() / 1048576.0;
    h = stats(time_views(hs, project, "hartley views"));
  }
  // The yardstick in the same run: FFTW's inverse 2-D transform of the image's size alone
  const double fft2d_ms =
      inverse_fft_2d_ms(width, height, spectrum.settings().precision, threads, a.views);
  // The spatial baseline on the first views
  std::vector<double> raysum_ms;
  for (int i = 0; i < std::min<int>(a.raysum_views, static_cast<int>(views.size())); ++i) {
    t0 = std::chrono::steady_clock::now();
    raysum(vol, views[i], threads);
    raysum_ms.push_back(ms_since(t0));
    progress.update("raysum views", (i + 1.0) / a.raysum_views);
  }

  const Stats f = stats(fourier_ms), r = stats(raysum_ms);
  const double ratio = r.median > 0 ? r.median / f.median : 0;
  const std::string kernel = describe_settings(spectrum);
  const std::string image = std::to_string(width) + "x" + std::to_string(height);
  const double peak_mb = peak_rss() / 1048576.0, spectrum_mb = spectrum.bytes() / 1048576.0,
               volume_mb = vol.voxel_count() * 4.0 / 1048576.0;
  const auto p = spectrum.padded_size();
  if (a.json) {
    const nlohmann::ordered_json j = {
        {"volume", what},
        {"image", image},
        {"kernel", kernel},
        {"threads", threads},
        {"cpu", cpu_model()},
        {"views", a.views},
        {"prepare_s", rounded(prepare_s, 4)},
        {"fftw_plan", fftw_plan},
        {"fourier_ms_median", rounded(f.median, 4)},
        {"fourier_ms_p10", rounded(f.p10, 4)},
        {"fourier_ms_p90", rounded(f.p90, 4)},
        {"raysum_views", raysum_ms.size()},
        {"raysum_ms_median", rounded(r.median, 3)},
        {"raysum_ms_p10", rounded(r.p10, 3)},
        {"raysum_ms_p90", rounded(r.p90, 3)},
        {"ratio", rounded(ratio, 2)},
        {"fft2d_ms_median", rounded(fft2d_ms, 4)},
        {"fft2d_ratio", rounded(f.median / fft2d_ms, 2)},
        {"views_per_s", rounded(1e3 / f.median, 1)},
        {"batch_views_per_s", rounded(batch_views_per_s, 1)},
        {"peak_rss_mb", rounded(peak_mb, 1)},
        {"spectrum_mb", rounded(spectrum_mb, 1)},
        {"volume_mb", rounded(volume_mb, 1)},
        {"hartley_prepare_s", rounded(hartley_prepare_s, 4)},
        {"hartley_ms_median", rounded(h.median, 4)},
        {"hartley_spectrum_mb", rounded(hartley_mb, 1)},
        {"lighting", lit.lighting.describe()},
        {"lit_ms_median", rounded(l.median, 4)},
        {"lit_ratio", rounded(l.median > 0 ? l.median / f.median : 0, 3)}};
    std::printf("%s\n", json_line(j).c_str());
    return;
  }
  progress.summary("benchmark done");
  std::printf("machine      %s, %d threads\n", cpu_model().c_str(), threads);
  std::printf("volume       %s\n", what.c_str());
  std::printf("image        %s, pixel %g\n", image.c_str(), views[0].pixel_spacing);
  std::printf("kernel       %s (padded %lldx%lldx%lld)\n", kernel.c_str(),
              static_cast<long long>(p[0]), static_cast<long long>(p[1]),
              static_cast<long long>(p[2]));
  std::printf("prepare      %.3f s (3-D transform plan: %s)\n", prepare_s, fftw_plan.c_str());
  std::printf("fourier      median %.3f ms  p10 %.3f  p90 %.3f  (%d views)  %.1f views/s\n",
              f.median, f.p10, f.p90, a.views, 1e3 / f.median);
  std::printf("fft 2-D      median %.3f ms (FFTW's %s inverse alone): a view takes %.1fx that\n",
              fft2d_ms, image.c_str(), f.median / fft2d_ms);
  if (a.hartley)
    std::printf(
        "hartley      median %.3f ms  p10 %.3f  p90 %.3f  prepare %.3f s  spectrum %.0f MiB\n",
        h.median, h.p10, h.p90, hartley_prepare_s, hartley_mb);
  if (lit.lighting.active())
    std::printf("lit          median %.3f ms  p10 %.3f  p90 %.3f  (%s): %.2fx the plain view\n",
                l.median, l.p10, l.p90, lit.lighting.describe().c_str(), l.median / f.median);
  if (!raysum_ms.empty())
    std::printf("raysum       median %.1f ms  p10 %.1f  p90 %.1f  (%zu views)\n", r.median, r.p10,
                r.p90, raysum_ms.size());
  if (ratio > 0) std::printf("ratio        %.1fx faster than raysum\n", ratio);
  if (a.batch) std::printf("batch        %.1f views/s (%d views)\n", batch_views_per_s, a.views);
  std::printf("memory       peak %.0f MiB (spectrum %.0f MiB, volume %.0f MiB)\n", peak_mb,
              spectrum_mb, volume_mb);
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
