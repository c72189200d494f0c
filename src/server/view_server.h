// fvr view's server: HTTP for the page, a WebSocket per viewer for frames (Boost.Beast).
#pragma once

#include <string>

#include "fvr/volume.h"

namespace fvr::server {

struct ViewServerOptions {
  std::string host = "127.0.0.1";
  int port = 8080;
  int max_size = 2048;      // largest image side a client may ask for
  std::string source_args;  // how `fvr render` names the volume (for "copy the command")
  bool quiet = false;
  int threads = 0;
};

// Builds the spectrum, serves until SIGINT or SIGTERM, returns the exit status (0 on a clean
// shutdown). Throws fvr::Error when the address cannot be bound. The caller blocks SIGINT and
// SIGTERM before starting any thread (they are taken with sigwait).
int run_view_server(const Volume& volume, const ViewServerOptions& options);

}  // namespace fvr::server
