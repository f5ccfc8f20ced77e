// `transgesture serve`: HTTP and WebSocket on one port (Boost.Beast). Asio I/O threads do the
// network; a fixed pool of compute threads advances every session in batched steps; the two
// meet only at per-session queues guarded by short locks (docs/protocol.md).
#pragma once
#include <filesystem>
#include <string>

#include "transgesture/transgesture.hpp"

namespace transgesture::server {

struct ServerOptions {
  std::string host = "127.0.0.1";
  int port = 8080;                    // 0: any free port (printed)
  int max_sessions = 1000;            // concurrent WebSocket sessions; more get HTTP 503
  std::string token;                  // empty: no authentication
  int threads = 0;                    // compute threads (0: one per core)
  int io_threads = 1;                 // network threads
  int batch = 64;                     // streams per batched product
  std::filesystem::path viewer;       // static files; empty: none
  size_t max_message = 1 << 20;       // bytes of one WebSocket message (more: close 1009)
  size_t max_upload = 64 << 20;       // bytes of a POST /v1/generate body (more: 413)
  int max_buffered_frames = 300;      // per session, waiting for the socket (10 s at 30 fps)
  double slow_timeout = 5;            // s a session may stay at that bound, then close 4000
  double drain_timeout = 30;          // s SIGTERM/SIGINT waits for open sessions
  std::string vmc_allow;              // VMC targets sessions may ask for (vmc_allow.hpp); empty: none
  std::filesystem::path vmc_map;      // humanoid map of the model's skeleton; empty: built in
  void Validate() const;
};

// The viewer folder a binary uses without --viewer: the source tree's viewer/ for a binary in
// its build tree, else PREFIX/share/transgesture/viewer next to the installed bin/.
std::filesystem::path default_viewer_dir();

// Serves until SIGTERM or SIGINT, then drains (open sessions get their remaining frames and
// done) and returns. Prints "serve: listening on http://HOST:PORT" to stdout when ready.
void run_server(const Generator& gen, const ServerOptions& options);

}  // namespace transgesture::server
