// The viewer's rendering: requests parsed and checked, rendered one at a time on one thread (in
// arrival order across viewers), each within a memory budget; the replies as WebSocket messages.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "fvr/filter.h"
#include "fvr/renderer.h"
#include "fvr/spectrum.h"
#include "fvr/view.h"
#include "fvr/volume.h"

namespace fvr::server {

struct ViewServerOptions;

// A render or save request, checked.
struct Request {
  long id = 0;
  std::string type;  // "render" or "save"
  View view;
  ProjectOptions project;
  std::optional<std::pair<double, double>> window;
  bool invert = false;
  double tolerance = 0;
};

// One WebSocket message of a reply.
struct Message {
  bool binary = false;
  std::string data;
};

// The error message a viewer gets for request `id`.
Message error_message(long id, const std::string& text);

// The request's id, when the message has a numeric one (errors echo it); 0 otherwise.
long request_id(const std::string& text);

// Runs jobs one at a time on its own thread, in the order they were posted. Jobs still queued
// when it is destroyed are dropped; the one running is waited for.
class Worker {
 public:
  Worker();
  ~Worker();
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;
  void post(std::function<void()> job);

 private:
  void run();
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  bool stop_ = false;
  std::thread thread_;
};

class FrameRenderer {
 public:
  // Builds the default spectrum and the info message. `memory_budget`: bytes one projection
  // may allocate (0: the default, min(1 GiB, a quarter of the memory available now)).
  FrameRenderer(const Volume& volume, const ViewServerOptions& options);

  // Parses and checks a message; throws fvr::UsageError (or fvr::Error) saying what is wrong.
  // Cheap and thread-safe.
  Request parse(const std::string& text) const;

  // The info message every viewer gets first (volume, default view, window presets).
  const std::string& info() const { return info_; }

  // Renders the request: a frame header and its 8-bit pixels, a PNG header and the file, or an
  // error. Call on one thread at a time (the worker's).
  std::vector<Message> render(const Request& r);

  std::size_t memory_budget() const { return budget_; }

 private:
  // The pipeline's renderer (fvr::Renderer, as fvr render uses it) of the default settings or
  // of a tolerance, made on demand.
  std::shared_ptr<const fvr::Renderer> renderer(double tolerance);
  RenderOptions options_at(double tolerance) const;

  const Volume& volume_;
  int threads_;
  std::optional<Quadrature> quadrature_;
  int max_size_;
  std::size_t budget_;
  std::shared_ptr<const fvr::Renderer> base_;
  std::map<double, std::shared_ptr<const fvr::Renderer>> by_tolerance_;  // a few, on demand
  std::string info_;
};

// The default budget of one projection: min(1 GiB, a quarter of the memory available now).
std::size_t default_memory_budget();

}  // namespace fvr::server
