// geodesic-server: serves geodesic.v1.GeodesicService until SIGTERM or SIGINT.
//
//   geodesic-server [--listen HOST:PORT] [--workers N] [--cache-bytes B]
//                   [--reference-cache-bytes B] [--max-result-bytes B]
//                   [--drain-seconds S] [--quiet]
//                   [--store DIR [--store-shared]] [--tls-cert FILE --tls-key FILE]
//                   [--auth-token-file FILE]
//                   [--max-vertices N] [--max-faces N] [--max-sources N] [--max-targets N]
//                   [--max-concurrent-uploads N] [--max-message-bytes B]
//                   [--max-upload-bytes B] [--max-list-response-bytes B] [--idle-timeout S]
//                   [--metrics-listen HOST:PORT]
//
// Per-request log lines go to stderr. On SIGTERM, SIGINT or SIGHUP the health service turns
// NOT_SERVING, running calls get --drain-seconds to finish, and the process exits with status 0.
// SIGHUP drains like SIGTERM: the server has no configuration to reload, and a foreground
// process whose terminal goes away should stop cleanly rather than die mid-call. A signal that
// arrives while the server is still starting (loading its store) ends the process at once, by
// that signal: nothing has been acknowledged yet. A start error (an address in use, a store
// directory another server holds, unusable files) exits with status 1 and one line on stderr.
// SIGPIPE is ignored: with stderr a pipe whose reader has gone, log lines are dropped and the
// server keeps serving.
#include <malloc.h>
#include <pthread.h>
#include <signal.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "core/huge_pages.h"
#include "server/geodesic_server.h"
#include "server/request_log.h"

namespace {

using geodesic::service::GeodesicServer;
using geodesic::service::RequestLog;
using geodesic::service::ServerOptions;
using geodesic::service::ServiceLimits;

constexpr char kUsage[] =
    "usage: geodesic-server [--listen HOST:PORT] [--workers N] [--cache-bytes B]\n"
    "                       [--reference-cache-bytes B] [--max-result-bytes B]\n"
    "                       [--drain-seconds S] [--quiet]\n"
    "                       [--store DIR [--store-shared]] [--tls-cert FILE --tls-key FILE]\n"
    "                       [--auth-token-file FILE] [--max-vertices N] [--max-faces N]\n"
    "                       [--max-sources N] [--max-targets N] [--max-concurrent-uploads N]\n"
    "                       [--max-message-bytes B] [--max-upload-bytes B]\n"
    "                       [--max-list-response-bytes B] [--idle-timeout S]\n"
    "                       [--metrics-listen HOST:PORT]\n";

constexpr char kHelp[] =
    "Serves geodesic distance queries over gRPC (geodesic.v1.GeodesicService, grpc.health.v1,\n"
    "server reflection).\n"
    "\n"
    "  --listen HOST:PORT           address to listen on (default 127.0.0.1:50051; port 0 picks\n"
    "                               a free port, reported in the 'listening' log line)\n"
    "  --workers N                  compute threads (default: one per hardware thread)\n"
    "  --cache-bytes B              mesh cache budget (default 4G); suffixes K, M, G, T (x1024)\n"
    "  --reference-cache-bytes B    reference-field cache budget (default 1G)\n"
    "  --max-result-bytes B         computed results held for calls still streaming them\n"
    "                               (default 1G, at least 1M); a result past it fails with\n"
    "                               RESOURCE_EXHAUSTED\n"
    "  --drain-seconds S            on SIGTERM/SIGINT/SIGHUP, time running calls get to finish\n"
    "                               (default 30)\n"
    "  --quiet                      no per-request log lines\n"
    "  --metrics-listen HOST:PORT   serve Prometheus metrics (text format) over plain HTTP at\n"
    "                               http://HOST:PORT/metrics (default: off; port 0 picks a free\n"
    "                               port, reported in the 'listening' log line)\n"
    "  --idle-timeout S             an upload that sends nothing, or a result stream the client\n"
    "                               does not read, for S seconds is ended with DEADLINE_EXCEEDED\n"
    "                               (default 60; 0: never)\n"
    "\n"
    "persistence:\n"
    "  --store DIR                  keep every uploaded mesh in DIR (created if absent): written\n"
    "                               and fsynced before the upload is acknowledged, reloaded on\n"
    "                               start (damaged files are skipped with a log line), removed\n"
    "                               by delete; a mesh evicted from memory is read back on use;\n"
    "                               one server per DIR (it holds DIR/.lock while it runs)\n"
    "  --store-shared               several servers share DIR (e.g. a ReadWriteMany volume):\n"
    "                               each finds the meshes the others stored, and a delete\n"
    "                               through one is seen by all; every server on DIR needs it\n"
    "\n"
    "security (default: plaintext, no authentication, loopback only):\n"
    "  --tls-cert FILE              PEM certificate chain; serve TLS (needs --tls-key)\n"
    "  --tls-key FILE               PEM private key of --tls-cert\n"
    "  --auth-token-file FILE       require 'authorization: Bearer <token>' on every\n"
    "                               GeodesicService call; the token is FILE's contents without\n"
    "                               surrounding whitespace (health and reflection stay open)\n"
    "\n"
    "limits (a request over one fails with RESOURCE_EXHAUSTED naming the limit):\n"
    "  --max-vertices N             vertices per uploaded mesh (default 10000000)\n"
    "  --max-faces N                faces per uploaded mesh (default 20000000)\n"
    "  --max-sources N              sources per distance request (default 100000)\n"
    "  --max-targets N              targets per distance request or matrix (default 1000000)\n"
    "  --max-concurrent-uploads N   uploads received at once; one more is refused at once\n"
    "                               (default 4)\n"
    "  --max-message-bytes B        largest request message (default 16M, at least 2M: uploads\n"
    "                               arrive in 1 MiB chunks)\n"
    "  --max-upload-bytes B         bytes of one file upload, refused as they arrive (default\n"
    "                               1K per --max-vertices vertex, from 1M to 4G)\n"
    "  --max-list-response-bytes B  mesh infos in one ListMeshes response (default 3M, under\n"
    "                               gRPC clients' default 4 MiB receive limit); pages stop short\n"
    "                               of it, and an unpaged listing over it is refused\n";

// "123", "64K", "512M", "4G", "1T" (binary multiples; an optional trailing "B" or "iB").
absl::StatusOr<std::size_t> ParseByteSize(const std::string& text) {
  std::string s = absl::AsciiStrToUpper(text);
  if (absl::EndsWith(s, "IB")) {
    s.resize(s.size() - 2);
  } else if (s.size() > 1 && s.back() == 'B') {
    s.pop_back();
  }
  std::size_t multiplier = 1;
  if (!s.empty()) {
    switch (s.back()) {
      case 'K':
        multiplier = std::size_t{1} << 10;
        break;
      case 'M':
        multiplier = std::size_t{1} << 20;
        break;
      case 'G':
        multiplier = std::size_t{1} << 30;
        break;
      case 'T':
        multiplier = std::size_t{1} << 40;
        break;
      default:
        break;
    }
    if (multiplier != 1) s.pop_back();
  }
  std::uint64_t value = 0;
  if (s.empty() || !absl::SimpleAtoi(s, &value) || value == 0 ||
      value > std::numeric_limits<std::size_t>::max() / multiplier) {
    return absl::InvalidArgumentError(
        absl::StrCat("\"", text, "\" is not a positive byte count (e.g. 1073741824, 512M, 4G)"));
  }
  return value * multiplier;
}

// Clients send uploads in 1 MiB chunks; a smaller limit would refuse every large upload.
constexpr std::size_t kMinMessageBytes = std::size_t{2} << 20;
// A few small fields.
constexpr std::size_t kMinResultBytes = std::size_t{1} << 20;
// A mesh's info with a 1 KiB name and a few boundary loops.
constexpr std::size_t kMinListResponseBytes = std::size_t{4} << 10;

struct Flags {
  ServerOptions options;
  bool quiet = false;
  bool help = false;
};

absl::StatusOr<Flags> ParseFlags(int argc, char** argv) {
  Flags flags;
  flags.options.log = &std::cerr;
  flags.options.event_log = &std::cerr;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    std::string value;
    bool has_value = false;
    if (const std::size_t eq = arg.find('='); arg.starts_with("--") && eq != std::string::npos) {
      value = arg.substr(eq + 1);
      arg = arg.substr(0, eq);
      has_value = true;
    }
    const auto take_value = [&]() -> absl::StatusOr<std::string> {
      if (has_value) return value;
      if (i + 1 >= argc) return absl::InvalidArgumentError(absl::StrCat(arg, " needs a value"));
      return std::string(argv[++i]);
    };
    if (arg == "--help" || arg == "-h") {
      flags.help = true;
    } else if (arg == "--quiet") {
      flags.quiet = true;
    } else if (arg == "--store-shared") {
      flags.options.store_shared = true;
    } else if (arg == "--listen" || arg == "--metrics-listen") {
      absl::StatusOr<std::string> v = take_value();
      if (!v.ok()) return v.status();
      (arg == "--listen" ? flags.options.listen_address : flags.options.metrics_listen_address) =
          *v;
    } else if (arg == "--workers") {
      absl::StatusOr<std::string> v = take_value();
      if (!v.ok()) return v.status();
      int workers = 0;
      if (!absl::SimpleAtoi(*v, &workers) || workers < 1 || workers > 1024) {
        return absl::InvalidArgumentError(
            absl::StrCat("--workers: \"", *v, "\" is not a thread count in 1..1024"));
      }
      flags.options.workers = workers;
    } else if (arg == "--cache-bytes" || arg == "--reference-cache-bytes") {
      absl::StatusOr<std::string> v = take_value();
      if (!v.ok()) return v.status();
      absl::StatusOr<std::size_t> bytes = ParseByteSize(*v);
      if (!bytes.ok())
        return absl::InvalidArgumentError(absl::StrCat(arg, ": ", bytes.status().message()));
      (arg == "--cache-bytes" ? flags.options.service.cache_bytes
                              : flags.options.service.reference_cache_bytes) = *bytes;
    } else if (arg == "--store" || arg == "--tls-cert" || arg == "--tls-key" ||
               arg == "--auth-token-file") {
      absl::StatusOr<std::string> v = take_value();
      if (!v.ok()) return v.status();
      if (v->empty())
        return absl::InvalidArgumentError(absl::StrCat(arg, " needs a non-empty value"));
      std::string& field = arg == "--store"      ? flags.options.store_directory
                           : arg == "--tls-cert" ? flags.options.tls_cert_file
                           : arg == "--tls-key"  ? flags.options.tls_key_file
                                                 : flags.options.auth_token_file;
      field = *v;
    } else if (arg == "--max-vertices" || arg == "--max-faces" || arg == "--max-sources" ||
               arg == "--max-targets" || arg == "--max-concurrent-uploads") {
      absl::StatusOr<std::string> v = take_value();
      if (!v.ok()) return v.status();
      // Vertex indices are 32-bit, so no count limit needs to go past 2^32.
      std::uint64_t count = 0;
      if (!absl::SimpleAtoi(*v, &count) || count < 1 || count > (std::uint64_t{1} << 32)) {
        return absl::InvalidArgumentError(
            absl::StrCat(arg, ": \"", *v, "\" is not a count in 1..4294967296"));
      }
      ServiceLimits& limits = flags.options.service.limits;
      if (arg == "--max-vertices") limits.max_mesh_vertices = count;
      if (arg == "--max-faces") limits.max_mesh_faces = count;
      if (arg == "--max-sources") limits.max_sources = count;
      if (arg == "--max-targets") limits.max_targets = count;
      if (arg == "--max-concurrent-uploads") limits.max_concurrent_uploads = count;
    } else if (arg == "--max-message-bytes") {
      absl::StatusOr<std::string> v = take_value();
      if (!v.ok()) return v.status();
      absl::StatusOr<std::size_t> bytes = ParseByteSize(*v);
      if (!bytes.ok() || *bytes < kMinMessageBytes ||
          *bytes > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
        return absl::InvalidArgumentError(
            absl::StrCat(arg, ": \"", *v,
                         "\" is not a byte count in 2M..2G-1 (uploads arrive in 1 MiB chunks)"));
      }
      flags.options.max_receive_message_bytes = static_cast<int>(*bytes);
    } else if (arg == "--max-upload-bytes") {
      absl::StatusOr<std::string> v = take_value();
      if (!v.ok()) return v.status();
      absl::StatusOr<std::size_t> bytes = ParseByteSize(*v);
      if (!bytes.ok() || *bytes > geodesic::service::kMaxFileBytes) {
        return absl::InvalidArgumentError(
            absl::StrCat(arg, ": \"", *v, "\" is not a byte count in 1..4G"));
      }
      flags.options.service.limits.max_file_bytes = *bytes;
    } else if (arg == "--max-result-bytes") {
      absl::StatusOr<std::string> v = take_value();
      if (!v.ok()) return v.status();
      absl::StatusOr<std::size_t> bytes = ParseByteSize(*v);
      if (!bytes.ok() || *bytes < kMinResultBytes) {
        return absl::InvalidArgumentError(
            absl::StrCat(arg, ": \"", *v, "\" is not a byte count of at least 1M"));
      }
      flags.options.service.result_bytes = *bytes;
    } else if (arg == "--max-list-response-bytes") {
      absl::StatusOr<std::string> v = take_value();
      if (!v.ok()) return v.status();
      absl::StatusOr<std::size_t> bytes = ParseByteSize(*v);
      if (!bytes.ok() || *bytes < kMinListResponseBytes || *bytes > (std::size_t{1} << 30)) {
        return absl::InvalidArgumentError(absl::StrCat(
            arg, ": \"", *v, "\" is not a byte count in 4K..1G (one mesh's info must fit)"));
      }
      flags.options.service.limits.max_list_response_bytes = *bytes;
    } else if (arg == "--idle-timeout") {
      absl::StatusOr<std::string> v = take_value();
      if (!v.ok()) return v.status();
      double seconds = 0;
      if (!absl::SimpleAtod(*v, &seconds) || !(seconds >= 0) || seconds > 86400) {
        return absl::InvalidArgumentError(
            absl::StrCat("--idle-timeout: \"", *v, "\" is not a number of seconds in 0..86400"));
      }
      flags.options.service.idle_timeout =
          std::chrono::milliseconds(static_cast<std::int64_t>(seconds * 1000 + 0.5));
    } else if (arg == "--drain-seconds") {
      absl::StatusOr<std::string> v = take_value();
      if (!v.ok()) return v.status();
      double seconds = 0;
      if (!absl::SimpleAtod(*v, &seconds) || !(seconds >= 0) || seconds > 86400) {
        return absl::InvalidArgumentError(
            absl::StrCat("--drain-seconds: \"", *v, "\" is not a number of seconds in 0..86400"));
      }
      flags.options.drain_timeout = absl::Seconds(seconds);
    } else {
      return absl::InvalidArgumentError(absl::StrCat("unknown argument \"", arg, "\""));
    }
  }
  if (flags.quiet) flags.options.log = nullptr;
  return flags;
}

}  // namespace

int main(int argc, char** argv) {
  geodesic::ReexecWithMallocHugePages(argv);
  absl::StatusOr<Flags> flags = ParseFlags(argc, argv);
  if (!flags.ok()) {
    std::cerr << "geodesic-server: " << flags.status().message() << "\n" << kUsage;
    return 2;
  }
  if (flags->help) {
    std::cout << kUsage << "\n" << kHelp;
    return 0;
  }

  // A log write to a closed pipe must fail (the line is dropped) rather than end the process.
  signal(SIGPIPE, SIG_IGN);

  // Buffers of 2 MiB and more (meshes, large fields, a big mesh's marches) are mapped and
  // unmapped on their own, on huge pages (core/huge_pages.h). By default glibc raises this
  // threshold after the first large free, and from then on freed large buffers stay resident in
  // the arena of whichever thread freed them: resident memory then grew with the number of
  // threads that happened to run the work (about 18 MiB more on a loaded machine in
  // ServiceProcessTest.ResidentMemoryStaysUnderTheCacheBudgets) rather than with what the
  // caches hold. Setting the threshold fixes it and stops the adjustment. At 2 MiB, the huge
  // page size, the smaller buffers a query allocates (a 50K-vertex march's state and field) are
  // reused from the arenas instead of being mapped, and faulted in page by page, afresh for every
  // query: a 100 x 100 matrix on 50K vertices took 15 % less time than at 256 KiB
  // (docs/benchmarks.md, "Python client").
  mallopt(M_MMAP_THRESHOLD, 2 << 20);

  // Block the shutdown signals in every thread (gRPC's and TBB's threads inherit this mask) and
  // take them synchronously on one thread, so the shutdown runs as ordinary code. That thread
  // runs from the start, so a signal during start-up is not left pending until it is over.
  sigset_t shutdown_signals;
  sigemptyset(&shutdown_signals);
  sigaddset(&shutdown_signals, SIGTERM);
  sigaddset(&shutdown_signals, SIGINT);
  sigaddset(&shutdown_signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &shutdown_signals, nullptr);

  RequestLog events(&std::cerr);
  std::mutex started_mutex;
  GeodesicServer* started = nullptr;  // set once Start has succeeded
  bool start_failed = false;
  std::thread signal_thread([&] {
    int signal_number = 0;
    sigwait(&shutdown_signals, &signal_number);
    std::lock_guard<std::mutex> lock(started_mutex);
    if (start_failed) return;  // woken by main, which reports the error
    const std::string_view name = signal_number == SIGTERM  ? "SIGTERM"
                                  : signal_number == SIGINT ? "SIGINT"
                                                            : "SIGHUP";
    if (started == nullptr) {
      // Still starting: nothing to drain. End the way the signal's default action would.
      events.Write(RequestLog::Line("event", "shutdown")
                       .Add("signal", name)
                       .Add("during", std::string_view("start-up")));
      signal(signal_number, SIG_DFL);
      sigset_t just_this;
      sigemptyset(&just_this);
      sigaddset(&just_this, signal_number);
      pthread_sigmask(SIG_UNBLOCK, &just_this, nullptr);
      raise(signal_number);
      std::_Exit(128 + signal_number);  // not reached
    }
    events.Write(RequestLog::Line("event", "shutdown").Add("signal", name));
    started->Shutdown();
  });

  absl::StatusOr<std::unique_ptr<GeodesicServer>> server = GeodesicServer::Start(flags->options);
  if (!server.ok()) {
    {
      std::lock_guard<std::mutex> lock(started_mutex);
      start_failed = true;
    }
    pthread_kill(signal_thread.native_handle(), SIGTERM);
    signal_thread.join();
    std::cerr << "geodesic-server: " << server.status().message() << "\n";
    return 1;
  }
  {
    std::lock_guard<std::mutex> lock(started_mutex);
    started = server->get();
  }
  events.Write(RequestLog::Line("event", "listening")
                   .Add("address", (*server)->address())
                   .Add("workers", static_cast<std::size_t>((*server)->workers()))
                   .Add("cache_bytes", flags->options.service.cache_bytes)
                   .Add("reference_cache_bytes", flags->options.service.reference_cache_bytes)
                   .Add("tls", (*server)->uses_tls())
                   .Add("auth", !flags->options.auth_token_file.empty())
                   .Add("metrics", std::string_view((*server)->metrics_address().empty()
                                                        ? "none"
                                                        : (*server)->metrics_address()))
                   .Add("store", std::string_view(flags->options.store_directory.empty()
                                                      ? "none"
                                                      : flags->options.store_directory))
                   .Add("store_shared", flags->options.store_shared));

  (*server)->Wait();
  signal_thread.join();
  events.Write(RequestLog::Line("event", "stopped"));
  return 0;
}
