// fvr view's server: HTTP for the page, a WebSocket per viewer for frames (Boost.Beast).
#pragma once

#include <cstddef>
#include <optional>
#include <stop_token>
#include <string>

#include "fvr/spectrum.h"

#include "fvr/volume.h"

namespace fvr::server {

struct ViewServerOptions {
  std::string host = "127.0.0.1";  // an IP address (checked with parse_listen_address)
  int port = 8080;
  int max_size = 2048;      // largest image side a client may ask for
  std::string source_args;  // how `fvr render` names the volume (for "copy the command")
  // The volume is in patient coordinates (LPS, mm): the page labels the image's edges with
  // anatomical directions (L/R, P/A, S/I) and gives lengths in mm.
  bool labels = false;
  bool quiet = false;
  int threads = 0;
  std::optional<Quadrature> quadrature;  // how the views integrate their slices (unset: default)
  // Seconds a connection has to send its request, and that a viewer may leave a ping
  // unanswered, before it is closed.
  double idle_timeout = 10;
  // Bytes one projection may allocate; 0: min(1 GiB, a quarter of the memory available).
  std::size_t memory_budget = 0;
  // At most this many viewers (WebSockets) and this many other connections at once; when the
  // latter are all taken, a new connection closes the oldest.
  int max_viewers = 32;
  int max_requests = 32;
};

// Builds the spectrum, serves until `stop` is requested (from any thread; a request made before
// or while the spectrum is built stops it as soon as it serves), returns the exit status (0 on
// a clean shutdown). Prints the viewer's URL, with its secret token, as the first line on
// stdout. Throws fvr::UsageError for a host that is not an IP address, fvr::Error when the
// address cannot be bound. Signals are the caller's: the server installs no handler and
// changes no signal mask (its sockets never raise SIGPIPE: Asio sends with MSG_NOSIGNAL).
int run_view_server(const Volume& volume, const ViewServerOptions& options, std::stop_token stop);

}  // namespace fvr::server
