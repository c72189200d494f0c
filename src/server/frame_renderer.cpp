// The viewer's rendering: request checks, the worker thread, the pipeline's renderer per
// tolerance, replies.
#include "frame_renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <new>
#include <nlohmann/json.hpp>
#include <tuple>

#include "fvr/error.h"
#include "fvr/io/image_output.h"
#include "fvr/memory.h"
#include "fvr/percentile.h"
#include "view_server.h"

namespace fvr::server {

namespace {

using json = nlohmann::json;

Vec3 vec3(const json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != 3)
    throw UsageError(std::string(key) + " must be an array of three numbers");
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    if (!j[key][i].is_number()) throw UsageError(std::string(key) + " must hold numbers");
    v[i] = j[key][i].get<double>();
    if (!std::isfinite(v[i])) throw UsageError(std::string(key) + " must be finite");
  }
  return v;
}

double number(const json& j, const char* key, double fallback, double lo, double hi) {
  if (!j.contains(key)) return fallback;
  if (!j[key].is_number()) throw UsageError(std::string(key) + " must be a number");
  const double v = j[key].get<double>();
  if (!std::isfinite(v) || v < lo || v > hi) throw UsageError(std::string(key) + " out of range");
  return v;
}

Message text(const json& j) {
  return {false, j.dump()};
}

}  // namespace

Message error_message(long id, const std::string& message) {
  return text({{"type", "error"}, {"id", id}, {"message", message}});
}

long request_id(const std::string& text) {
  try {
    const json j = json::parse(text);
    if (j.is_object() && j.contains("id") && j["id"].is_number_integer())
      return j["id"].get<long>();
  } catch (const std::exception&) {
  }
  return 0;
}

// --- Worker -----------------------------------------------------------------------------

Worker::Worker() : thread_([this] { run(); }) {}

Worker::~Worker() {
  {
    std::lock_guard l(m_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void Worker::post(std::function<void()> job) {
  {
    std::lock_guard l(m_);
    jobs_.push_back(std::move(job));
  }
  cv_.notify_one();
}

void Worker::run() {
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock l(m_);
      cv_.wait(l, [&] { return stop_ || !jobs_.empty(); });
      if (stop_) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    try {
      job();
    } catch (const std::exception&) {
      // A job reports its own errors; one that escapes must not end the worker
    }
  }
}

// --- FrameRenderer ---------------------------------------------------------------------------

std::size_t default_memory_budget() {
  constexpr std::size_t gib = std::size_t{1} << 30;
  return std::min(gib, available_memory() / 4);
}

FrameRenderer::FrameRenderer(const Volume& volume, const ViewServerOptions& options)
    : volume_(volume),
      threads_(options.threads),
      quadrature_(options.quadrature),
      max_size_(options.max_size),
      budget_(options.memory_budget > 0 ? options.memory_budget : default_memory_budget()) {
  base_ = std::make_shared<const fvr::Renderer>(volume, options_at(0));

  // Window presets from the histogram of a typical projection (the default view): the
  // percentiles that bound all of it, its thinner part and its denser part
  const auto& g = base_->geometry();
  const View def = resolve_view({}, g);
  const auto [lo, hi] = value_range(volume);
  const Image img = base_->render(def)[0];
  const double q[] = {0.005, 0.995, 0.01, 0.60, 0.40, 0.999};
  const std::vector<double> at = percentiles(img.pixels, q);
  json presets = json::array();
  for (const auto& [name, lo, hi] :
       {std::tuple{"full range (0.5-99.5 %)", at[0], at[1]},
        std::tuple{"thin (1-60 %)", at[2], at[3]}, std::tuple{"dense (40-99.9 %)", at[4], at[5]}})
    if (hi > lo) presets.push_back({{"name", name}, {"window", {lo, hi}}});
  const Volume& v = volume;
  info_ = json{{"type", "info"},
               {"size", {v.size[0], v.size[1], v.size[2]}},
               {"spacing", {v.spacing.x, v.spacing.y, v.spacing.z}},
               {"center", {def.center.x, def.center.y, def.center.z}},
               {"extent", 2 * g.projected_half_extent(def.right)},
               {"range", {lo, hi}},
               {"presets", presets},
               {"default_width", def.width},
               {"default_height", def.height},
               {"pixel_spacing", def.pixel_spacing},
               {"settings", base_->describe()},
               {"source", options.source_args},
               {"max_size", options.max_size},
               {"memory_budget", budget_},
               {"labels", options.labels}}
              .dump();
}

Request FrameRenderer::parse(const std::string& text) const {
  json j;
  try {
    j = json::parse(text);
  } catch (const std::exception&) {
    throw UsageError("the message is not JSON");
  }
  if (!j.is_object() || !j.contains("type") || !j["type"].is_string())
    throw UsageError("the message has no type");
  Request r;
  r.type = j["type"].get<std::string>();
  if (r.type != "render" && r.type != "save") throw UsageError("unknown message type");
  r.id = static_cast<long>(number(j, "id", 0, -1e15, 1e15));
  ViewRequest v;
  v.direction = vec3(j, "direction");
  v.up = vec3(j, "up");
  v.center = vec3(j, "center");
  v.width = static_cast<int>(number(j, "width", 0, 1, max_size_));
  v.height = static_cast<int>(number(j, "height", 0, 1, max_size_));
  if (v.width < 1 || v.height < 1) throw UsageError("width and height are required");
  v.pixel_spacing = number(j, "pixel_spacing", 0, 1e-6, 1e6);
  const auto& g = base_->geometry();
  r.view = resolve_view(v, g);
  r.project.level = r.type == "save" ? 0 : static_cast<int>(number(j, "level", 0, 0, 6));
  if (j.contains("filter") && j["filter"].is_string() && !j["filter"].get<std::string>().empty())
    r.project.filter =
        FrequencyFilter::parse(j["filter"].get<std::string>(), 1 / (8 * g.min_spacing()));
  r.project.lighting.depth_cue = number(j, "depth_cue", 0, 0, 1);
  if (j.contains("shade") && !j["shade"].is_string())
    throw UsageError("shade must be a string \"LX,LY,LZ[,AMBIENT]\"");
  if (j.contains("shade") && !j["shade"].get<std::string>().empty()) {
    const Lighting shade = Lighting::parse_shade(j["shade"].get<std::string>());
    r.project.lighting.light = shade.light;
    r.project.lighting.ambient = shade.ambient;
  }
  if (j.contains("window") && j["window"].is_array()) {
    if (j["window"].size() != 2 || !j["window"][0].is_number() || !j["window"][1].is_number())
      throw UsageError("window must be \"auto\" or [lo, hi]");
    const double lo = j["window"][0].get<double>(), hi = j["window"][1].get<double>();
    if (!std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo))
      throw UsageError("window needs finite lo < hi");
    r.window = std::pair{lo, hi};
  }
  r.invert = j.contains("invert") && j["invert"].is_boolean() && j["invert"].get<bool>();
  r.tolerance = number(j, "tolerance", 0, 0, 0.1);
  if (r.tolerance > 0 && r.tolerance < 2e-7) throw UsageError("tolerance below 2e-7");
  return r;
}

RenderOptions FrameRenderer::options_at(double tolerance) const {
  RenderOptions o;
  o.spectrum.threads = threads_;
  o.spectrum.tolerance = tolerance;
  o.spectrum.quadrature = quadrature_;
  return o;
}

std::shared_ptr<const fvr::Renderer> FrameRenderer::renderer(double tolerance) {
  if (tolerance == 0) return base_;
  auto it = by_tolerance_.find(tolerance);
  if (it != by_tolerance_.end()) return it->second;
  if (by_tolerance_.size() >= 2) by_tolerance_.erase(std::prev(by_tolerance_.end()));
  const auto made = std::make_shared<const fvr::Renderer>(volume_, options_at(tolerance));
  return by_tolerance_.emplace(tolerance, made).first->second;
}

std::vector<Message> FrameRenderer::render(const Request& request) {
  Request r = request;
  Image img;
  double ms = 0;
  try {
    const auto renderer_at = renderer(r.tolerance);
    r.project.memory_limit = budget_;  // the core checks it before allocating
    const auto t0 = std::chrono::steady_clock::now();
    img = renderer_at->render(r.view, r.project)[0];
    ms = 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  } catch (const Error& e) {
    return {error_message(r.id, e.what())};
  } catch (const std::bad_alloc&) {
    return {error_message(r.id, "the server ran out of memory for this view")};
  }
  const auto window = r.window ? *r.window : io::auto_window(img);
  if (r.type == "render") {
    const std::vector<std::uint8_t> grey = io::grey8(img, window, r.invert);
    return {text({{"type", "frame"},
                  {"id", r.id},
                  {"width", img.width},
                  {"height", img.height},
                  {"ms", ms},
                  {"level", r.project.level},
                  {"window", {window.first, window.second}}}),
            {true, std::string(grey.begin(), grey.end())}};
  }
  // The PNG fvr render writes for this view, encoded in memory
  std::string png;
  try {
    png = io::encode_png(img, window, r.invert, 8);
  } catch (const Error& e) {
    return {error_message(r.id, e.what())};
  }
  return {text({{"type", "png"}, {"id", r.id}, {"bytes", png.size()}}), {true, std::move(png)}};
}

}  // namespace fvr::server
