// granserve's command-line flags.
#pragma once

#include <string>
#include <vector>

namespace gran {

struct ServerOptions {
  std::string host = "127.0.0.1";  ///< loopback unless told otherwise
  int port = 8080;                 ///< 0 picks a free port
  std::string web_root;            ///< empty: default_web_root()
  std::string presets_dir;         ///< empty: default_presets_dir()
  std::string data_dir;            ///< empty: sessions are not persisted
  int threads = 32;                ///< HTTP worker threads (a live stream holds one)
  int max_sessions = 16;
  /// Largest request body in MiB (413 beyond it). A saved session's state
  /// carries every sample, about 150 bytes each, so 64 MiB restores a
  /// session of some 4e5 samples; each HTTP thread may hold one such body.
  int max_body_mib = 64;
  /// Preset of the session created at start when none was restored; "none":
  /// start without one.
  std::string default_session = "snapshot";
  /// With --data-dir: wall seconds between autosaves of the sessions that
  /// changed (a crash loses at most this much of a run).
  int save_interval = 30;
  /// Samples one session keeps (a run that reaches it pauses): about 130
  /// bytes each for two species, so 2e6 is some 260 MB per session.
  long long max_samples = 2'000'000;
  /// Disks one event-driven session may have (about 130 bytes each).
  long long max_disks = 1'000'000;
  /// MiB the series of every session take together (runs pause beyond it):
  /// with --max-samples it bounds the server's largest allocation.
  int max_series_mib = 4096;
  /// Wall seconds one analysis may compute on its HTTP thread (503 beyond).
  int analysis_seconds = 120;
  /// MiB the running analyses may hold together (each declares its peak
  /// before it starts; beyond it: wait, then 503 with Retry-After).
  int analysis_mib = 2048;
  /// A file whose first line is the token every request must carry; empty:
  /// off loopback a fresh token is made at start (printed in the URL), on
  /// loopback none is required (access_policy.h).
  std::string token_file;
  /// Seconds to wait for another server's lock on --data-dir (it may still be
  /// saving after SIGTERM) before refusing to start.
  double lock_wait_seconds = 30.0;
};

/// The usage text, listing every flag.
const char* server_usage();

/// Parses argv (without the program name). Throws UsageError naming the flag
/// and the allowed values. Sets `help` for --help.
ServerOptions parse_server_options(const std::vector<std::string>& args, bool& help);

}  // namespace gran
