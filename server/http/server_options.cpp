#include "server/http/server_options.h"

#include <charconv>

#include "server/io/usage_error.h"

namespace gran {

const char* server_usage() {
  return "usage: granserve [--host 127.0.0.1] [--port 8080] [--web-root DIR] [--presets DIR]\n"
         "                 [--data-dir DIR] [--threads N] [--max-sessions N]\n"
         "                 [--max-body-mib N] [--default-session PRESET|none]\n"
         "                 [--save-interval SECONDS] [--max-samples N] [--max-disks N]\n"
         "                 [--max-series-mib N] [--analysis-seconds SECONDS] [--analysis-mib N]\n"
         "                 [--token-file FILE]\n"
         "Off loopback (--host 0.0.0.0, ...) every request needs a token: the one\n"
         "in --token-file's first line, else a fresh one printed in the URL at start.\n";
}

namespace {

int parse_int(const std::string& flag, const std::string& text, int lo, int hi) {
  int value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || value < lo || value > hi) {
    throw UsageError{flag + " = \"" + text + "\": allowed an integer from " +
                     std::to_string(lo) + " to " + std::to_string(hi)};
  }
  return value;
}

}  // namespace

ServerOptions parse_server_options(const std::vector<std::string>& args, bool& help) {
  ServerOptions o;
  help = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& flag = args[i];
    if (flag == "--help" || flag == "-h") {
      help = true;
      continue;
    }
    if (i + 1 >= args.size()) throw UsageError{"unknown flag or missing value: " + flag};
    const std::string& value = args[++i];
    if (flag == "--host") {
      if (value.empty()) throw UsageError{"--host: empty; allowed an IP address or host name"};
      o.host = value;
    } else if (flag == "--port") {
      o.port = parse_int(flag, value, 0, 65535);
    } else if (flag == "--web-root") {
      o.web_root = value;
    } else if (flag == "--presets") {
      o.presets_dir = value;
    } else if (flag == "--data-dir") {
      o.data_dir = value;
    } else if (flag == "--threads") {
      o.threads = parse_int(flag, value, 1, 256);
    } else if (flag == "--default-session") {
      if (value.empty()) throw UsageError{"--default-session: empty; allowed a preset name or none"};
      o.default_session = value;
    } else if (flag == "--max-sessions") {
      o.max_sessions = parse_int(flag, value, 1, 10000);
    } else if (flag == "--max-body-mib") {
      o.max_body_mib = parse_int(flag, value, 1, 4096);
    } else if (flag == "--analysis-mib") {
      o.analysis_mib = parse_int(flag, value, 16, 1 << 20);
    } else if (flag == "--analysis-seconds") {
      o.analysis_seconds = parse_int(flag, value, 1, 86400);
    } else if (flag == "--save-interval") {
      o.save_interval = parse_int(flag, value, 1, 86400);
    } else if (flag == "--max-samples") {
      o.max_samples = parse_int(flag, value, 1000, 1'000'000'000);
    } else if (flag == "--max-disks") {
      o.max_disks = parse_int(flag, value, 1, 100'000'000);
    } else if (flag == "--token-file") {
      if (value.empty())
        throw UsageError{"--token-file: empty; allowed a file whose first line is the token"};
      o.token_file = value;
    } else if (flag == "--max-series-mib") {
      o.max_series_mib = parse_int(flag, value, 1, 1 << 20);
    } else {
      throw UsageError{"unknown flag: " + flag};
    }
  }
  return o;
}

}  // namespace gran
