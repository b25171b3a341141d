// The server side of granserve (server/http_server.*, server/session.*):
//   - stream throughput: samples per second one client reads from
//     /stream of a finished session with a long series;
//   - 50 sessions running and streaming at once, one client each;
//   - the server's overhead on a session's events per second: the same run
//     of panels4-C through the bare engine (Simulation::advance in a loop),
//     through a session without clients, and through a session watched like
//     the browser does it (a stream, status at 4 Hz, a snapshot at 2 Hz).
//     The three are interleaved, round after round, so that a change in the
//     machine's load hits them alike; the medians are reported.
// The server runs in-process on a free loopback port. Benchmarks report,
// they never fail.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "core/edmd/simulation.h"
#include "server/io/config_json.h"
#include "server/http/http_server.h"
#include "server/io/presets.h"
#include "server/sessions/session.h"
#include "server/sessions/session_manager.h"

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

class BenchServer {
 public:
  BenchServer() : server_(options()) {
    port_ = server_.bind();
    thread_ = std::thread([this] { server_.listen(); });
    server_.wait_until_ready();
  }
  ~BenchServer() {
    server_.stop();
    thread_.join();
  }
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(120, 0);
    return c;
  }
  gran::HttpServer& server() { return server_; }

  std::string create(const json& body) {
    auto res = client().Post("/api/sessions", body.dump(), "application/json");
    return res && res->status == 201 ? json::parse(res->body)["id"].get<std::string>() : "";
  }
  void run(const std::string& id, const json& body) {
    client().Post(("/api/sessions/" + id + "/run").c_str(), body.dump(), "application/json");
  }
  void pause(const std::string& id) {
    client().Post(("/api/sessions/" + id + "/pause").c_str(), "{}", "application/json");
  }
  /// Waits (without polling HTTP) until the session stops running.
  void wait_stopped(const std::string& id) {
    auto s = server_.sessions().get(id);
    while (s->state() == gran::SessionState::kRunning) {
      s->wait_for_news(s->sample_count(), s->version(), std::chrono::milliseconds(50));
    }
  }

 private:
  static gran::ServerOptions options() {
    gran::ServerOptions o;
    o.port = 0;
    o.presets_dir = std::string(GRAN_SOURCE_DIR) + "/assets/presets";
    o.web_root = std::string(GRAN_SOURCE_DIR) + "/web";
    o.threads = 64;
    o.max_sessions = 64;
    o.default_session = "none";
    return o;
  }
  gran::HttpServer server_;
  int port_ = 0;
  std::thread thread_;
};

/// Reads /stream of `id` from `since` until `count` samples (or `stop`);
/// returns the samples and adds the bytes read to `bytes`.
std::uint64_t stream_samples(const BenchServer& srv, const std::string& id, std::uint64_t since,
                             std::uint64_t count, std::uint64_t& bytes,
                             const std::atomic<bool>* stop = nullptr) {
  std::uint64_t samples = 0;
  std::string carry;  // the last bytes of the previous chunk
  httplib::Client c = srv.client();
  c.Get(("/api/sessions/" + id + "/stream?since=" + std::to_string(since)).c_str(),
        [&](const char* data, std::size_t len) {
          bytes += len;
          // Every sample event starts with "id: " right after a newline.
          std::string text = carry + std::string(data, len);
          for (std::size_t at = text.find("\nid: "); at != std::string::npos;
               at = text.find("\nid: ", at + 1)) {
            ++samples;
          }
          carry = text.substr(text.size() > 4 ? text.size() - 4 : 0);
          return samples < count && !(stop && stop->load());
        });
  return samples;
}

void BM_StreamThroughput(benchmark::State& state) {
  BenchServer srv;
  const std::uint64_t n = static_cast<std::uint64_t>(state.range(0));
  const std::string id = srv.create({{"preset", "snapshot"}});
  srv.run(id, {{"cycles", n}});
  srv.wait_stopped(id);
  std::uint64_t bytes = 0, samples = 0;
  for (auto _ : state) samples += stream_samples(srv, id, 0, n, bytes);
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
  state.counters["bytes_per_s"] =
      benchmark::Counter(static_cast<double>(bytes), benchmark::Counter::kIsRate);
  state.counters["bytes_per_sample"] = static_cast<double>(bytes) / std::max<double>(samples, 1);
}
BENCHMARK(BM_StreamThroughput)->Arg(20000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FiftySessionsStreaming(benchmark::State& state) {
  const int sessions = static_cast<int>(state.range(0));
  const double seconds = 5.0;
  BenchServer srv;
  std::vector<std::string> ids;
  for (int k = 0; k < sessions; ++k) {
    ids.push_back(srv.create({{"preset", "panels4-C"}, {"seed", k + 1}}));
  }
  double samples_per_s = 0, events_per_s = 0, max_lag = 0, mean_lag = 0;
  for (auto _ : state) {
    std::atomic<bool> stop{false};
    const std::size_t n = ids.size();
    std::vector<std::uint64_t> got(n), bytes(n), since(n), events0(n), taken(n);
    std::vector<std::thread> readers;
    for (std::size_t k = 0; k < n; ++k) {
      auto s = srv.server().sessions().get(ids[k]);
      events0[k] = s->status()["events"];
      since[k] = s->sample_count();
    }
    const auto t0 = Clock::now();
    for (std::size_t k = 0; k < n; ++k) {
      srv.run(ids[k], json::object());
      readers.emplace_back(
          [&, k] { got[k] = stream_samples(srv, ids[k], since[k], UINT64_MAX, bytes[k], &stop); });
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    std::uint64_t events = 0;
    for (std::size_t k = 0; k < n; ++k) {
      auto s = srv.server().sessions().get(ids[k]);
      events += s->status()["events"].get<std::uint64_t>() - events0[k];
    }
    for (const std::string& id : ids) srv.pause(id);
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    // Streams see the pause (a status event) and deliver what is left; give
    // them a moment, count what was taken, then end them by deleting the
    // sessions (a stream of an idle session only sends keepalives).
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    for (std::size_t k = 0; k < n; ++k) {
      taken[k] = srv.server().sessions().get(ids[k])->sample_count() - since[k];
    }
    stop = true;
    for (const std::string& id : ids) srv.server().sessions().remove(id);
    for (auto& r : readers) r.join();
    std::uint64_t total = 0;
    max_lag = mean_lag = 0;
    for (std::size_t k = 0; k < n; ++k) {
      total += got[k];
      const double lag = static_cast<double>(taken[k]) - static_cast<double>(got[k]);
      max_lag = std::max(max_lag, lag);
      mean_lag += lag / static_cast<double>(n);
    }
    samples_per_s = static_cast<double>(total) / wall;
    events_per_s = static_cast<double>(events) / wall;
  }
  state.counters["sessions"] = sessions;
  state.counters["samples_delivered_per_s"] = samples_per_s;
  state.counters["events_per_s_all_sessions"] = events_per_s;
  state.counters["undelivered_max"] = max_lag;
  state.counters["undelivered_mean"] = mean_lag;
}
BENCHMARK(BM_FiftySessionsStreaming)
    ->Arg(50)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

double cpu_seconds(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// One way of running `cycles` of panels4-C, measured.
struct Measured {
  double events = 0, wall = 0, sim_cpu = 0, server_cpu = 0;
};

// On a loaded machine (the team's 2 cores run builds) wall-clock rates move
// by a factor 3 from one second to the next; the CPU time of the simulating
// thread does not. Both are reported: events per wall second, events per CPU
// second of the simulating thread, and the CPU the server spends besides it
// (HTTP threads, stream formatting, rendering), as a share of the simulation's.
void BM_ServerOverhead(benchmark::State& state) {
  const double cycles = static_cast<double>(state.range(0));
  const int rounds = static_cast<int>(state.range(1));
  const gran::PresetStore presets(std::string(GRAN_SOURCE_DIR) + "/assets/presets");
  const gran::SimConfig config = gran::sim_config_from_json(presets.load("panels4-C"));
  BenchServer srv;
  std::vector<Measured> bare, quiet, watched;
  auto session_run = [&](bool watch) {
    const std::string id = srv.create({{"preset", "panels4-C"}});
    std::atomic<bool> stop{false};
    std::atomic<double> client_cpu{0.0};
    std::vector<std::thread> clients;
    if (watch) {
      clients.emplace_back([&] {
        std::uint64_t bytes = 0;
        stream_samples(srv, id, 0, UINT64_MAX, bytes, &stop);
        client_cpu = client_cpu + cpu_seconds(CLOCK_THREAD_CPUTIME_ID);
      });
      clients.emplace_back([&] {
        httplib::Client c = srv.client();
        for (int tick = 0; !stop; ++tick) {
          c.Get(("/api/sessions/" + id).c_str());
          if (tick % 2 == 0) {
            c.Get(("/api/sessions/" + id + "/snapshot.png?width=400&height=300").c_str());
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(250));
        }
        client_cpu = client_cpu + cpu_seconds(CLOCK_THREAD_CPUTIME_ID);
      });
    }
    const double p0 = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID);
    const double m0 = cpu_seconds(CLOCK_THREAD_CPUTIME_ID);
    const auto t0 = Clock::now();
    srv.run(id, {{"cycles", cycles}});
    srv.wait_stopped(id);
    Measured m;
    m.wall = std::chrono::duration<double>(Clock::now() - t0).count();
    const json status = srv.server().sessions().get(id)->status();
    stop = true;
    srv.server().sessions().remove(id);  // ends the stream
    for (auto& c : clients) c.join();
    const double p1 = cpu_seconds(CLOCK_PROCESS_CPUTIME_ID);
    const double m1 = cpu_seconds(CLOCK_THREAD_CPUTIME_ID);
    m.events = status["events"].get<double>();
    m.sim_cpu = status["progress"]["cpu_seconds"].get<double>();
    // Everything else the process did: minus this thread (the benchmark's
    // own HTTP calls) and the client threads (the "browser").
    m.server_cpu = (p1 - p0) - (m1 - m0) - client_cpu.load() - m.sim_cpu;
    return m;
  };
  for (auto _ : state) {
    for (int round = 0; round < rounds; ++round) {
      {
        // The bare engine, sampling as a session does.
        gran::Simulation sim(config);
        const double c0 = cpu_seconds(CLOCK_THREAD_CPUTIME_ID);
        const auto t0 = Clock::now();
        const double t_end = cycles / config.drive.frequency;
        while (sim.time() < t_end) {
          sim.advance(t_end, 200000);
          benchmark::DoNotOptimize(sim.take_samples());
        }
        Measured m;
        m.wall = std::chrono::duration<double>(Clock::now() - t0).count();
        m.sim_cpu = cpu_seconds(CLOCK_THREAD_CPUTIME_ID) - c0;
        m.events = static_cast<double>(sim.events());
        bare.push_back(m);
      }
      quiet.push_back(session_run(false));
      watched.push_back(session_run(true));
    }
  }
  auto med = [](const std::vector<Measured>& v, auto f) {
    std::vector<double> x;
    for (const Measured& m : v) x.push_back(f(m));
    return median(x);
  };
  auto per_wall = [](const Measured& m) { return m.events / m.wall; };
  auto per_cpu = [](const Measured& m) { return m.events / m.sim_cpu; };
  auto server_share = [](const Measured& m) { return 100.0 * m.server_cpu / m.sim_cpu; };
  if (std::getenv("GRAN_BENCH_VERBOSE")) {
    for (std::size_t k = 0; k < bare.size(); ++k) {
      std::fprintf(stderr,
                   "round %zu: events/s wall bare %.4g quiet %.4g watched %.4g; per CPU s "
                   "bare %.4g quiet %.4g watched %.4g; server CPU %.2f%% / %.2f%%\n",
                   k, per_wall(bare[k]), per_wall(quiet[k]), per_wall(watched[k]),
                   per_cpu(bare[k]), per_cpu(quiet[k]), per_cpu(watched[k]),
                   server_share(quiet[k]), server_share(watched[k]));
    }
  }
  const double bw = med(bare, per_wall), qw = med(quiet, per_wall), ww = med(watched, per_wall);
  const double bc = med(bare, per_cpu), qc = med(quiet, per_cpu), wc = med(watched, per_cpu);
  state.counters["wall_bare_eps"] = bw;
  state.counters["wall_quiet_eps"] = qw;
  state.counters["wall_watched_eps"] = ww;
  state.counters["cpu_bare_eps"] = bc;
  state.counters["cpu_quiet_eps"] = qc;
  state.counters["cpu_watched_eps"] = wc;
  state.counters["overhead_cpu_quiet_pct"] = 100.0 * (1.0 - qc / bc);
  state.counters["overhead_cpu_watched_pct"] = 100.0 * (1.0 - wc / bc);
  state.counters["server_cpu_quiet_pct"] = med(quiet, server_share);
  state.counters["server_cpu_watched_pct"] = med(watched, server_share);
}
BENCHMARK(BM_ServerOverhead)
    ->Args({4000, 7})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace
