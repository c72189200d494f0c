// fvr view: the interactive X-ray viewer in the browser.
#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <charconv>
#include <memory>
#include <stop_token>
#include <thread>

#include "access.h"
#include "commands.h"
#include "fvr/error.h"
#include "parse.h"
#include "view_server.h"

namespace fvr::cli {

namespace {

struct ViewArgs {
  SourceArgs source;
  std::string host = "127.0.0.1";
  int port = 8080;
  int max_size = 2048;
  int threads = 0;
  std::string quadrature;  // empty: the spectrum's default
  double idle_timeout = 10;
  double view_memory_mib = 0;
  bool quiet = false;
};

// The shortest decimal that reads back as the same double.
std::string exact(double x) {
  char text[32];
  return std::string(text, std::to_chars(text, text + sizeof text, x).ptr);
}

// The input as fvr render takes it, for the viewer's "copy the command".
std::string source_args(const SourceArgs& a) {
  std::string s;
  const auto quote = [](const std::string& t) {
    std::string q = "'";
    for (char c : t) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
  };
  if (a.input.empty())
    s = "--phantom " + a.phantom + " --size-3d " + std::to_string(a.size_3d);
  else
    s = quote(a.input);
  if (a.hu) s += " --hu --mu-water " + exact(a.mu_water);
  if (!a.background.empty()) s += " --background " + a.background;
  if (a.nan_as) s += " --nan-as " + exact(*a.nan_as);
  return s;
}

// SIGINT and SIGTERM ask for a stop: blocked in every thread (so this must exist before any
// other thread starts, which inherit the mask) and taken by one thread with sigwait, not by a
// handler. Ending, it wakes that thread with a SIGTERM of its own.
class StopOnSignal {
 public:
  StopOnSignal() {
    sigemptyset(&signals_);
    sigaddset(&signals_, SIGINT);
    sigaddset(&signals_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals_, nullptr);
    thread_ = std::thread([this] {
      for (;;) {
        int sig = 0;
        sigwait(&signals_, &sig);
        if (done_) return;
        stop_.request_stop();  // later signals are taken too, and change nothing
      }
    });
  }
  ~StopOnSignal() {
    done_ = true;
    pthread_kill(thread_.native_handle(), SIGTERM);
    thread_.join();
  }
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;
  std::stop_token token() const { return stop_.get_token(); }

 private:
  sigset_t signals_;
  std::stop_source stop_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

void run(const ViewArgs& a) {
  const StopOnSignal stop;
  if (a.port < 0 || a.port > 65535) throw UsageError("--port: must be 0 to 65535");
  if (a.max_size < 16 || a.max_size > 8192) throw UsageError("--max-size: must be 16 to 8192");
  check_threads(a.threads);
  server::parse_listen_address(a.host);  // before loading the volume
  if (!(a.idle_timeout >= 0.1 && a.idle_timeout <= 3600))
    throw UsageError("--idle-timeout: must be 0.1 to 3600 seconds");
  if (!(a.view_memory_mib >= 0 && a.view_memory_mib <= 1 << 24))
    throw UsageError("--view-memory: must be 0 to 16777216 MiB");
  Progress progress(a.quiet);
  std::string what;
  const Volume vol = load_volume(a.source, progress, &what);
  server::ViewServerOptions opt;
  opt.host = a.host;
  opt.port = a.port;
  opt.max_size = a.max_size;
  opt.threads = a.threads;
  opt.quiet = a.quiet;
  opt.idle_timeout = a.idle_timeout;
  opt.memory_budget = static_cast<std::size_t>(a.view_memory_mib * 1024 * 1024);
  if (!a.quadrature.empty())
    opt.quadrature = a.quadrature == "gauss" ? Quadrature::gauss : Quadrature::lattice;
  // "Copy command" names the quadrature with the volume
  opt.source_args =
      source_args(a.source) + (a.quadrature.empty() ? "" : " --quadrature " + a.quadrature);
  opt.labels = !a.source.input.empty();  // a file's world is a patient's (LPS); the phantom's not
  progress.summary("serving " + what);
  const int status = server::run_view_server(vol, opt, stop.token());
  if (status != 0) throw Error("the viewer stopped with an error");
}

}  // namespace

void add_view_command(CLI::App& app) {
  auto args = std::make_shared<ViewArgs>();
  auto* cmd = app.add_subcommand("view", "Serve an interactive X-ray viewer to the browser");
  add_source_options(*cmd, args->source);
  cmd->add_option("--host", args->host,
                  "IP address to listen on (any but loopback warns: see docs/viewer.md)")
      ->capture_default_str();
  cmd->add_option("--port", args->port, "Port (0: any free port)")->capture_default_str();
  cmd->add_option("--max-size", args->max_size, "Largest image side a viewer may request")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "Threads (default: all cores)");
  cmd->add_option("--quadrature", args->quadrature, "gauss (default) or lattice (as render)")
      ->check(CLI::IsMember({"lattice", "gauss"}));
  cmd->add_option("--idle-timeout", args->idle_timeout,
                  "Seconds a connection may take to send its request, or a viewer to answer a "
                  "ping")
      ->capture_default_str();
  cmd->add_option("--view-memory", args->view_memory_mib,
                  "MiB one view may allocate (default: 1024, or a quarter of the available "
                  "memory if less)");
  cmd->add_flag("-q,--quiet", args->quiet, "No progress on stderr");
  cmd->callback([args] { run(*args); });
}

}  // namespace fvr::cli
