// The geodesic-server executable as a separate process (fork/exec), for what only a real process
// shows: its resident memory under small cache budgets, and SIGTERM while clients are running
// queries.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/geodesic_client.h"
#include "common/mesh_id.h"
#include "core/file_bytes.h"
#include "core/prepared_mesh.h"
#include "gmock/gmock.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "proto/conversions.h"
#include "server/mesh_store.h"
#include "tests/analytic_meshes.h"
#include "tests/service_test_fixture.h"

namespace geodesic::service {
namespace {

// The client library and the test fixture (tests/service_test_fixture.h), throughout.
using namespace client;        // NOLINT(google-build-using-namespace)
using namespace test_support;  // NOLINT(google-build-using-namespace)
using Clock = std::chrono::steady_clock;

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// geodesic-server started with `args` (plus --listen 127.0.0.1:0), its stderr in a file, or in a
// pipe the test reads (StderrTo::kPipe).
class ServerProcess {
 public:
  enum class StderrTo { kFile, kPipe };

  // Starts the process and waits for its 'listening' line; nullptr (and a test failure) when it
  // does not report one.
  static std::unique_ptr<ServerProcess> Start(const std::vector<std::string>& args,
                                              StderrTo stderr_to = StderrTo::kFile) {
    std::unique_ptr<ServerProcess> process = Launch(args, stderr_to);
    const std::string marker = "event=listening address=";
    for (int i = 0; i < 400; ++i) {
      const std::string log = process->Log();
      // Only a whole line: one read may see the line half written.
      const std::size_t at = log.find(marker);
      if (at != std::string::npos && log.find('\n', at) != std::string::npos) {
        const std::size_t begin = at + marker.size();
        process->address_ = log.substr(begin, log.find_first_of(" \n", begin) - begin);
        return process;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(25));
    }
    ADD_FAILURE() << "geodesic-server did not report its address; log:\n" << process->Log();
    return nullptr;
  }

  // Starts the process without waiting for anything.
  static std::unique_ptr<ServerProcess> Launch(const std::vector<std::string>& args,
                                               StderrTo stderr_to = StderrTo::kFile) {
    auto process = std::unique_ptr<ServerProcess>(new ServerProcess);
    process->log_path_ =
        absl::StrCat(::testing::TempDir(), "/geodesic_server_", getpid(), "_", next_id_++, ".log");
    // Emptied here, before the child exists: a file of the same name may remain from an earlier
    // process with this pid, and Start must not read that one's "listening" line (it did, now
    // and then, once pids had wrapped around).
    if (stderr_to == StderrTo::kFile) {
      const int log = open(process->log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      EXPECT_GE(log, 0) << "cannot create " << process->log_path_;
      if (log >= 0) close(log);
    }
    std::vector<std::string> argv_strings = {GEODESIC_SERVER, "--listen", "127.0.0.1:0"};
    argv_strings.insert(argv_strings.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& s : argv_strings) argv.push_back(s.data());
    argv.push_back(nullptr);
    int pipe_fds[2] = {-1, -1};
    if (stderr_to == StderrTo::kPipe) EXPECT_EQ(pipe2(pipe_fds, O_CLOEXEC), 0);
    const pid_t pid = fork();
    if (pid == 0) {
      // Only async-signal-safe calls between fork and exec.
      if (stderr_to == StderrTo::kPipe) {
        dup2(pipe_fds[1], STDERR_FILENO);
      } else {
        const int log = open(process->log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (log >= 0) dup2(log, STDERR_FILENO);
      }
      execv(argv[0], argv.data());
      _exit(127);
    }
    process->pid_ = pid;
    if (stderr_to == StderrTo::kPipe) {
      close(pipe_fds[1]);
      process->pipe_ = pipe_fds[0];
    }
    return process;
  }

  ~ServerProcess() {
    CloseStderrPipe();
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (!log_path_.empty()) unlink(log_path_.c_str());
  }

  const std::string& address() const { return address_; }
  // What the process wrote to stderr so far (from the pipe: what arrived since the last call,
  // appended to what came before).
  std::string Log() const {
    if (pipe_ < 0) return ReadFile(log_path_);
    char buffer[4096];
    for (;;) {
      pollfd ready{pipe_, POLLIN, 0};
      if (poll(&ready, 1, 0) != 1) break;
      const ssize_t n = read(pipe_, buffer, sizeof(buffer));
      if (n <= 0) break;
      piped_.append(buffer, static_cast<std::size_t>(n));
    }
    return piped_;
  }
  // Closes the read end of the stderr pipe: the process's next log write meets a broken pipe.
  void CloseStderrPipe() {
    if (pipe_ >= 0) close(pipe_);
    pipe_ = -1;
  }
  // True while the process has not exited.
  bool Running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == 0) return true;
    exited_by_signal_ = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
    pid_ = 0;
    return false;
  }

  // A field of /proc/PID/status in bytes ("VmRSS", "VmHWM").
  std::size_t StatusBytes(const std::string& field) const {
    std::ifstream status(absl::StrCat("/proc/", pid_, "/status"));
    std::string line;
    while (std::getline(status, line)) {
      if (line.rfind(field + ":", 0) == 0) {
        return std::stoull(line.substr(field.size() + 1)) * 1024;  // reported in kB
      }
    }
    ADD_FAILURE() << "no " << field << " in /proc/" << pid_ << "/status";
    return 0;
  }

  // Resets VmHWM to the current VmRSS, so that a later VmHWM is the peak since this call.
  void ResetPeakRss() const { std::ofstream(absl::StrCat("/proc/", pid_, "/clear_refs")) << "5"; }

  void Signal(int signal_number) { kill(pid_, signal_number); }

  // Waits up to `timeout` for the process to exit; its exit status, or -1 when it did not exit
  // normally in time.
  int WaitForExit(std::chrono::milliseconds timeout) {
    const Clock::time_point end = Clock::now() + timeout;
    while (Clock::now() < end) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = 0;
        exited_by_signal_ = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return -1;
  }
  // The signal that ended the process, when WaitForExit saw it end by one (else 0).
  int exited_by_signal() const { return exited_by_signal_; }

 private:
  ServerProcess() = default;
  static inline int next_id_ = 0;
  pid_t pid_ = 0;
  int pipe_ = -1;
  mutable std::string piped_;
  int exited_by_signal_ = 0;
  std::string log_path_;
  std::string address_;
};

double MiB(std::size_t bytes) { return bytes / 1048576.0; }

// The holed grid moved by `shift` along z: the same size, a different content id.
TriangleMesh ShiftedHoledGrid(int n, double shift) {
  const TriangleMesh base = MakeHoledGrid(n);
  std::vector<Vec3> positions(base.positions().begin(), base.positions().end());
  for (Vec3& p : positions) p.z += shift;
  absl::StatusOr<TriangleMesh> mesh =
      TriangleMesh::Create(std::move(positions),
                           std::vector<Triangle>(base.triangles().begin(), base.triangles().end()));
  EXPECT_TRUE(mesh.ok()) << mesh.status();
  return *std::move(mesh);
}

// Meshes uploaded well past the mesh cache budget and queries well past the reference cache
// budget: the server's resident memory stays under the budgets plus a stated allowance over the
// idle server, and the cache evicts (only what fits is listed; early meshes are NOT_FOUND).
TEST(ServiceProcessTest, ResidentMemoryStaysUnderTheCacheBudgets) {
  constexpr std::size_t kCacheBytes = 24 << 20;
  constexpr std::size_t kReferenceCacheBytes = 8 << 20;
  constexpr int kMeshes = 16;
  constexpr int kGridSize = 150;  // ~21K vertices, ~4 MB per prepared mesh
  std::unique_ptr<ServerProcess> server = ServerProcess::Start(
      {"--workers", "2", "--quiet", "--cache-bytes", std::to_string(kCacheBytes),
       "--reference-cache-bytes", std::to_string(kReferenceCacheBytes)});
  ASSERT_NE(server, nullptr);
  std::unique_ptr<GeodesicClient> client = GeodesicClient::Connect(server->address());
  ASSERT_TRUE(client->CheckHealth().ok());
  const std::size_t idle_rss = server->StatusBytes("VmRSS");

  std::vector<std::string> ids;
  std::size_t mesh_bytes = 0;
  std::size_t max_rss = idle_rss;
  for (int i = 0; i < kMeshes; ++i) {
    absl::StatusOr<v1::MeshInfo> info = client->UploadMesh(ShiftedHoledGrid(kGridSize, i));
    ASSERT_TRUE(info.ok()) << "mesh " << i << ": " << info.status();
    ids.push_back(info->mesh_id());
    mesh_bytes = std::max<std::size_t>(mesh_bytes, info->memory_bytes());
    // Queries on the newest mesh, each a new reference field (~0.2 MB) for the reference cache.
    for (VertexId source = 0; source < 8; ++source) {
      RemoteDistanceRequest request;
      request.mesh_id = info->mesh_id();
      request.method = source % 2 ? DistanceMethod::kOpenBoundary : DistanceMethod::kFastMarching;
      request.sources = {SurfacePoint::AtVertex(source * 1000)};
      absl::StatusOr<RemoteDistanceResult> result = client->ComputeDistance(request);
      ASSERT_TRUE(result.ok()) << result.status();
    }
    max_rss = std::max(max_rss, server->StatusBytes("VmRSS"));
  }
  const std::size_t peak_rss = server->StatusBytes("VmHWM");

  // The allowance over the idle server and the two budgets: the transient of one upload per
  // worker (received arrays, the mesh being validated and prepared: about twice the prepared
  // size) and the workspace of one march per worker, plus 16 MiB of allocator slack. The slack
  // holds on a loaded machine too because geodesic-server fixes glibc's mmap threshold: with
  // glibc's default, freed large buffers stayed in the arena of whichever thread freed them, and
  // the peak grew with how many threads the load spread the work over (78-79 MiB measured with
  // the machine busy against 60-67 MiB idle, and 88.9 MiB once under a parallel ctest).
  const std::size_t allowance = 2 * (2 * mesh_bytes + mesh_bytes) + (std::size_t{16} << 20);
  const std::size_t bound = idle_rss + kCacheBytes + kReferenceCacheBytes + allowance;
  std::printf(
      "idle RSS %.1f MiB; %d meshes of %.1f MiB into a %.0f MiB cache; RSS max sampled %.1f MiB, "
      "peak (VmHWM) %.1f MiB; bound %.1f MiB (allowance %.1f MiB)\n",
      MiB(idle_rss), kMeshes, MiB(mesh_bytes), MiB(kCacheBytes), MiB(max_rss), MiB(peak_rss),
      MiB(bound), MiB(allowance));
  EXPECT_GT(kMeshes * mesh_bytes, 2 * kCacheBytes) << "the uploads do not exceed the budget";
  EXPECT_LT(peak_rss, bound);

  absl::StatusOr<v1::ListMeshesResponse> list = client->ListMeshes();
  ASSERT_TRUE(list.ok()) << list.status();
  EXPECT_LE(list->cache_bytes_used(), kCacheBytes);
  EXPECT_EQ(static_cast<std::size_t>(list->meshes_size()), kCacheBytes / mesh_bytes);
  EXPECT_EQ(list->meshes(0).mesh_id(), ids.back());  // most recently used first
  for (int i = 0; i < kMeshes / 2; ++i) {
    EXPECT_EQ(client->GetMeshInfo(ids[i]).status().code(), absl::StatusCode::kNotFound) << i;
  }
  // The reference cache evicted too: the newest mesh's first field is no longer cached.
  RemoteDistanceRequest first;
  first.mesh_id = ids.back();
  first.method = DistanceMethod::kFastMarching;
  first.sources = {SurfacePoint::AtVertex(0)};
  absl::StatusOr<RemoteDistanceResult> again = client->ComputeDistance(first);
  ASSERT_TRUE(again.ok()) << again.status();
  first.sources = {SurfacePoint::AtVertex(7000)};
  absl::StatusOr<RemoteDistanceResult> recent = client->ComputeDistance(first);
  ASSERT_TRUE(recent.ok()) << recent.status();
  EXPECT_TRUE(recent->reference_cache_hit) << "the most recent field should still be cached";
}

// SIGTERM while clients run queries: the running calls finish with correct results within the
// drain period, calls made after the signal are UNAVAILABLE, and the process exits 0.
TEST(ServiceProcessTest, SigtermUnderLoadDrainsRunningCallsAndRefusesNewOnes) {
  // 20 s; 80 s in a sanitizer build (GEODESIC_TEST_TIME_SCALE), where the four instrumented
  // queries alone take about 19 s and the drain's cancel would fail them.
  constexpr int kDrainSeconds = 20 * GEODESIC_TEST_TIME_SCALE;
  constexpr int kClients = 4;
  std::unique_ptr<ServerProcess> server =
      ServerProcess::Start({"--workers", "1", "--drain-seconds", std::to_string(kDrainSeconds)});
  ASSERT_NE(server, nullptr);
  // Large enough that each query takes a few hundred milliseconds even on a fast machine: the
  // later queries on the one worker are then still running well after the refused late call.
  std::shared_ptr<const PreparedMesh> local = PreparedMesh::Create(MakeHoledGrid(600));
  std::string mesh_id;
  {
    absl::StatusOr<v1::MeshInfo> info =
        GeodesicClient::Connect(server->address())->UploadMesh(local->mesh());
    ASSERT_TRUE(info.ok()) << info.status();
    mesh_id = info->mesh_id();
  }
  std::vector<RemoteDistanceRequest> requests(kClients);
  std::vector<std::vector<double>> expected(kClients);
  {
    // The mesh's first open-boundary query builds its holes' crossing tables (seconds here, a
    // minute under a sanitizer); made now, so that the four queries below are plain ones.
    client::ClientOptions patient;
    patient.timeout = absl::Seconds(300);
    RemoteDistanceRequest first;
    first.mesh_id = mesh_id;
    first.method = DistanceMethod::kOpenBoundary;
    first.sources = {SurfacePoint::AtVertex(1)};
    absl::StatusOr<RemoteDistanceResult> built =
        GeodesicClient::Connect(server->address(), patient)->ComputeDistance(first);
    ASSERT_TRUE(built.ok()) << built.status();
  }
  for (int c = 0; c < kClients; ++c) {
    requests[c].mesh_id = mesh_id;
    requests[c].method = DistanceMethod::kOpenBoundary;
    requests[c].lambda = 0.25 * c;
    requests[c].sources = {SurfacePoint::AtVertex(static_cast<VertexId>(1000 * c + 5)),
                           SurfacePoint::InFace(static_cast<FaceId>(700 * c), {0.3, 0.3, 0.4})};
    expected[c] = LocalCompute(*local, requests[c]).distance;
  }

  // Each client sends its query; the server's one worker runs them one at a time, so the later
  // ones are still queued or running when the signal arrives.
  std::vector<absl::StatusOr<RemoteDistanceResult>> results(kClients,
                                                            absl::UnknownError("not run"));
  std::vector<Clock::time_point> finished_at(kClients);
  std::vector<std::thread> threads;
  std::atomic<int> started{0};
  for (int c = 0; c < kClients; ++c) {
    threads.emplace_back([&, c] {
      std::unique_ptr<GeodesicClient> client = GeodesicClient::Connect(server->address());
      ASSERT_TRUE(client->CheckHealth().ok());  // connected before the query is sent
      ++started;
      results[c] = client->ComputeDistance(requests[c]);
      finished_at[c] = Clock::now();
    });
  }
  while (started.load() < kClients) std::this_thread::yield();
  // Time for every query to reach the server (a call still in flight when the process exits is
  // reset, not drained): 500 ms, while the four queries take about 1.2 s on the one worker.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const Clock::time_point signalled_at = Clock::now();
  server->Signal(SIGTERM);
  // Once the server has logged the signal, new calls are refused.
  for (int i = 0; i < 400 && server->Log().find("event=shutdown") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  client::ClientOptions short_timeout;
  short_timeout.timeout = absl::Seconds(5);
  std::unique_ptr<GeodesicClient> late = GeodesicClient::Connect(server->address(), short_timeout);
  RemoteDistanceRequest late_request = requests[0];
  late_request.sources = {SurfacePoint::AtVertex(3)};
  const absl::Status late_status = late->ComputeDistance(late_request).status();
  const Clock::time_point late_at = Clock::now();

  for (std::thread& t : threads) t.join();
  const int exit_status = server->WaitForExit(std::chrono::seconds(kDrainSeconds + 10));
  const double exit_s = std::chrono::duration<double>(Clock::now() - signalled_at).count();

  EXPECT_EQ(late_status.code(), absl::StatusCode::kUnavailable) << late_status;
  int finished_after_signal = 0;
  for (int c = 0; c < kClients; ++c) {
    ASSERT_TRUE(results[c].ok()) << "client " << c << ": " << results[c].status();
    EXPECT_TRUE(BitwiseEqual(results[c]->distance, expected[c])) << "client " << c;
    if (finished_at[c] > late_at) ++finished_after_signal;
  }
  std::printf("%d of %d queries finished after the refused late call; exit %.2f s after SIGTERM\n",
              finished_after_signal, kClients, exit_s);
  EXPECT_GE(finished_after_signal, 1) << "no query was running through the drain";
  EXPECT_EQ(exit_status, 0);
  EXPECT_LT(exit_s, kDrainSeconds);
  const std::string log = server->Log();
  EXPECT_NE(log.find("event=shutdown signal=SIGTERM"), std::string::npos) << log;
  EXPECT_NE(log.find("event=stopped"), std::string::npos) << log;
}

// The port of a "host:port" address.
std::string PortOf(const std::string& address) { return address.substr(address.rfind(':') + 1); }

// A second server on a port that a running server holds must not start (gRPC would otherwise
// bind it with SO_REUSEPORT and share the traffic): it exits with status 1 and says why.
TEST(ServiceProcessTest, ASecondServerOnAPortInUseFailsToStart) {
  std::unique_ptr<ServerProcess> first = ServerProcess::Start({"--workers", "1"});
  ASSERT_NE(first, nullptr);
  std::unique_ptr<ServerProcess> second = ServerProcess::Launch(
      {"--workers", "1", "--listen", absl::StrCat("127.0.0.1:", PortOf(first->address()))});
  const int exit_status = second->WaitForExit(std::chrono::seconds(20));
  EXPECT_EQ(exit_status, 1) << second->Log();
  EXPECT_NE(second->Log().find("cannot listen on 127.0.0.1:" + PortOf(first->address())),
            std::string::npos)
      << second->Log();
  EXPECT_EQ(second->Log().find("event=listening"), std::string::npos) << second->Log();
  // The first server still has the port to itself.
  EXPECT_TRUE(GeodesicClient::Connect(first->address())->CheckHealth().ok());
}

// With stderr a pipe whose reader has gone, every log line meets EPIPE: the server drops the
// line (SIGPIPE is ignored) and keeps serving.
TEST(ServiceProcessTest, AClosedStderrPipeDoesNotStopTheServer) {
  std::unique_ptr<ServerProcess> server =
      ServerProcess::Start({"--workers", "1"}, ServerProcess::StderrTo::kPipe);
  ASSERT_NE(server, nullptr);
  server->CloseStderrPipe();
  std::unique_ptr<GeodesicClient> client = GeodesicClient::Connect(server->address());
  for (int i = 0; i < 5; ++i) {
    // Each call writes a request line to the broken pipe.
    absl::StatusOr<v1::MeshInfo> info = client->UploadMesh(ShiftedHoledGrid(20, i));
    ASSERT_TRUE(info.ok()) << "upload " << i << ": " << info.status();
    RemoteDistanceRequest request;
    request.mesh_id = info->mesh_id();
    request.sources = {SurfacePoint::AtVertex(0)};
    ASSERT_TRUE(client->ComputeDistance(request).ok()) << "query " << i;
    ASSERT_TRUE(server->Running()) << "the server ended after call " << i;
  }
  EXPECT_TRUE(client->ListMeshes().ok());
  EXPECT_TRUE(server->Running());
  server->Signal(SIGTERM);
  EXPECT_EQ(server->WaitForExit(std::chrono::seconds(20)), 0);
}

// SIGHUP (a closed terminal, or an operator's habit) drains and exits like SIGTERM.
TEST(ServiceProcessTest, SighupDrainsAndExitsLikeSigterm) {
  std::unique_ptr<ServerProcess> server = ServerProcess::Start({"--workers", "1"});
  ASSERT_NE(server, nullptr);
  ASSERT_TRUE(GeodesicClient::Connect(server->address())->CheckHealth().ok());
  server->Signal(SIGHUP);
  EXPECT_EQ(server->WaitForExit(std::chrono::seconds(20)), 0)
      << "ended by signal " << server->exited_by_signal() << "; log:\n"
      << server->Log();
  const std::string log = server->Log();
  EXPECT_NE(log.find("event=shutdown signal=SIGHUP"), std::string::npos) << log;
  EXPECT_NE(log.find("event=stopped"), std::string::npos) << log;
}

// A signal while the server is still starting (here: loading a store that takes seconds) ends it
// at once, by that signal, instead of waiting for the start to finish.
TEST(ServiceProcessTest, SigtermDuringStartUpEndsTheProcessAtOnce) {
  test_support::TemporaryDirectory store;
  // 80 distinct meshes: preparing them takes seconds, on any machine this test runs on.
  for (int i = 0; i < 80; ++i) {
    const TriangleMesh mesh = ShiftedHoledGrid(150, i);
    ASSERT_TRUE(WriteFileBytes(store / (MeshId::Of(mesh).str() + MeshStore::kSuffix),
                               EncodeStoredMesh("m", mesh))
                    .ok());
  }
  std::unique_ptr<ServerProcess> server =
      ServerProcess::Launch({"--workers", "1", "--store", store.path()});
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_EQ(server->Log().find("event=listening"), std::string::npos)
      << "the store loaded within 300 ms; the test needs a slower start";
  const Clock::time_point signalled_at = Clock::now();
  server->Signal(SIGTERM);
  server->WaitForExit(std::chrono::seconds(60));
  const double exit_s = std::chrono::duration<double>(Clock::now() - signalled_at).count();
  EXPECT_EQ(server->exited_by_signal(), SIGTERM) << server->Log();
  EXPECT_LT(exit_s, 2.0) << "the start-up ran on after SIGTERM";
  const std::string log = server->Log();
  EXPECT_NE(log.find("event=shutdown signal=SIGTERM during=start-up"), std::string::npos) << log;
  EXPECT_EQ(log.find("event=listening"), std::string::npos) << log;
}

// Runs truncated_upload_child against `address`: it sends a complete mesh in a file upload that
// declares no size, and is killed with SIGKILL (no cancel, no half-close) once the message is
// written. Returns when the child is gone.
void KillAnUploadMidStream(const std::string& address, int shift) {
  int out[2] = {-1, -1};
  ASSERT_EQ(pipe2(out, O_CLOEXEC), 0);
  std::string program = TRUNCATED_UPLOAD_CHILD;
  std::string address_arg = address;
  std::string shift_arg = std::to_string(shift);
  char* argv[] = {program.data(), address_arg.data(), shift_arg.data(), nullptr};
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out[1], STDOUT_FILENO);
    execv(argv[0], argv);
    _exit(127);
  }
  close(out[1]);
  char said[8] = {};
  const ssize_t n = read(out[0], said, sizeof(said) - 1);  // "sent", or EOF if it failed
  close(out[0]);
  EXPECT_EQ(std::string(said, n > 0 ? static_cast<std::size_t>(n) : 0), "sent\n");
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
}

// How many UploadMesh calls the server has logged, and how many of them ended OK.
struct UploadLines {
  int calls = 0;
  int ok = 0;
};
UploadLines CountUploadLines(const std::string& log) {
  UploadLines lines;
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);) {
    if (line.find("rpc=UploadMesh") == std::string::npos) continue;
    ++lines.calls;
    if (line.find("status=OK") != std::string::npos) ++lines.ok;
  }
  return lines;
}

// A stream that ends without the client's half-close did not finish, even when what arrived
// parses as a mesh: a file upload of unknown size whose client is killed mid-stream (SIGKILL,
// so no cancel) is never stored, in memory or in the store. Before, 9 of 20 such uploads were
// stored, and 8 of 8 with --store.
TEST(ServiceProcessTest, AnUploadWhoseClientIsKilledMidStreamIsNeverStored) {
  constexpr int kTries = 20;
  test_support::TemporaryDirectory store;
  for (const bool with_store : {false, true}) {
    SCOPED_TRACE(with_store ? "--store" : "in memory only");
    std::vector<std::string> args = {"--workers", "2"};
    if (with_store) args.insert(args.end(), {"--store", store.path()});
    std::unique_ptr<ServerProcess> server = ServerProcess::Start(args);
    ASSERT_NE(server, nullptr);
    for (int i = 0; i < kTries; ++i) KillAnUploadMidStream(server->address(), i);
    // Every killed upload has ended (each call logs one line when it is done).
    UploadLines lines;
    for (int wait = 0; wait < 800 && (lines = CountUploadLines(server->Log())).calls < kTries;
         ++wait) {
      std::this_thread::sleep_for(std::chrono::milliseconds(25));
    }
    ASSERT_EQ(lines.calls, kTries) << server->Log();
    EXPECT_EQ(lines.ok, 0) << "uploads acknowledged as stored:\n" << server->Log();
    std::unique_ptr<GeodesicClient> client = GeodesicClient::Connect(server->address());
    absl::StatusOr<v1::ListMeshesResponse> list = client->ListMeshes();
    ASSERT_TRUE(list.ok()) << list.status();
    EXPECT_EQ(list->meshes_size(), 0);
    EXPECT_EQ(list->cache_bytes_used(), 0u);
    if (with_store) {
      for (const std::filesystem::directory_entry& entry :
           std::filesystem::directory_iterator(store.path())) {
        EXPECT_NE(entry.path().extension(), MeshStore::kSuffix) << entry.path();
      }
    }
    // The same upload, finished cleanly, is stored.
    const std::string obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";
    EXPECT_TRUE(client->UploadMeshBytes(obj, "obj").ok());
  }
}

// Waits (up to 20 s) for the server's log line of a call of `rpc` and returns it ("" if none).
std::string WaitForCallLine(const ServerProcess& server, const std::string& rpc) {
  const std::string marker = "rpc=" + rpc + " ";
  for (int wait = 0; wait < 800; ++wait) {
    std::istringstream in(server.Log());
    for (std::string line; std::getline(in, line);) {
      if (line.find(marker) != std::string::npos) return line;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  return "";
}

std::unique_ptr<v1::GeodesicService::Stub> StubFor(const std::string& address) {
  return v1::GeodesicService::NewStub(
      grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
}

// The case for names: 40 tiny meshes with 8 MiB names under --cache-bytes 1M. Each is
// refused on its header (names are limited to 1 KiB) and the server's memory stays where it was,
// but for the message being parsed. Before, names were outside the cache budget and unbounded:
// the 40 uploads were all acknowledged and took the server to 1.06 GB.
TEST(ServiceProcessTest, LongNamesAreRefusedOnTheHeaderAndHoldNoMemory) {
  constexpr int kUploads = 40;
  const std::string name(std::size_t{8} << 20, 'n');
  std::unique_ptr<ServerProcess> server =
      ServerProcess::Start({"--workers", "2", "--quiet", "--cache-bytes", "1M"});
  ASSERT_NE(server, nullptr);
  std::unique_ptr<GeodesicClient> client = GeodesicClient::Connect(server->address());
  absl::StatusOr<client::ServingStatus> health = client->CheckHealth();
  ASSERT_TRUE(health.ok()) << health.status() << "\n" << server->Log();
  server->ResetPeakRss();
  const std::size_t rss_before = server->StatusBytes("VmRSS");
  for (int i = 0; i < kUploads; ++i) {
    absl::StatusOr<v1::MeshInfo> info = client->UploadMesh(ShiftedHoledGrid(20, i), name);
    ASSERT_EQ(info.status().code(), absl::StatusCode::kInvalidArgument) << info.status();
    EXPECT_NE(info.status().message().find("mesh name has 8388608 bytes"), std::string::npos)
        << info.status();
  }
  absl::StatusOr<v1::ListMeshesResponse> list = client->ListAllMeshes();
  ASSERT_TRUE(list.ok()) << list.status();
  EXPECT_EQ(list->meshes_size(), 0);
  // The header being received and parsed: gRPC's receive buffers, the serialized message and the
  // parsed name (up to four copies of 8 MiB), two of those while one refused call is still being
  // torn down as the next arrives, and 16 MiB of allocator slack.
  const std::size_t peak_rss = server->StatusBytes("VmHWM");
  const std::size_t bound = rss_before + 6 * name.size() + (std::size_t{16} << 20);
  std::printf("RSS before %.1f MiB, peak %.1f MiB, bound %.1f MiB (unbounded: %.0f MiB of names)\n",
              MiB(rss_before), MiB(peak_rss), MiB(bound), MiB(kUploads * name.size()));
  EXPECT_LT(peak_rss, bound);
}

// A server started with `args`, ShiftedHoledGrid(n, 0) uploaded to it, and a first plain-FMM
// query from vertex 0, whose field has the size of every result of the test. The peak RSS is
// reset after it, and the RSS read.
struct GridServer {
  std::unique_ptr<ServerProcess> server;
  std::unique_ptr<GeodesicClient> client;
  v1::MeshInfo info;
  RemoteDistanceRequest query;
  std::size_t result_bytes = 0;
  std::size_t rss_before = 0;
};

void StartWithGrid(const std::vector<std::string>& args, int n, GridServer* grid) {
  grid->server = ServerProcess::Start(args);
  ASSERT_NE(grid->server, nullptr);
  grid->client = GeodesicClient::Connect(grid->server->address());
  absl::StatusOr<v1::MeshInfo> info = grid->client->UploadMesh(ShiftedHoledGrid(n, 0));
  ASSERT_TRUE(info.ok()) << info.status();
  grid->info = *std::move(info);
  grid->query.mesh_id = grid->info.mesh_id();
  grid->query.method = DistanceMethod::kFastMarching;
  grid->query.sources = {SurfacePoint::AtVertex(0)};
  absl::StatusOr<RemoteDistanceResult> first = grid->client->ComputeDistance(grid->query);
  ASSERT_TRUE(first.ok()) << first.status();
  grid->result_bytes = first->distance.size() * sizeof(double);
  grid->server->ResetPeakRss();
  grid->rss_before = grid->server->StatusBytes("VmRSS");
}

// A client that sends a batch and reads none of it: the server computes only a few results ahead
// of what the client has read (twice the workers), so its memory does not grow with the batch,
// and once a write has waited --idle-timeout the call ends with DEADLINE_EXCEEDED, which the
// client reads after the chunks that were on their way. Before, all 1024 results of such a batch
// were computed and held (45 -> 607 MB), for as long as the client kept the call open.
TEST(ServiceProcessTest, AnUnreadBatchHoldsFewResultsAndEndsAtTheIdleTimeout) {
  constexpr int kRequests = 128;
  // A reference cache too small for one field: every result owns its field (the answer of a
  // cached FMM field shares it).
  GridServer grid;
  ASSERT_NO_FATAL_FAILURE(StartWithGrid(
      {"--workers", "1", "--idle-timeout", "4", "--reference-cache-bytes", "64K"}, 200, &grid));
  const auto& [server, client, info, query, result_bytes, rss_before] = grid;

  // Plain FMM from a different vertex each: a field of its own, a few milliseconds each.
  v1::BatchComputeRequest batch;
  for (int i = 0; i < kRequests; ++i) {
    v1::DistanceRequest* request = batch.add_requests();
    request->set_mesh_id(info.mesh_id());
    request->set_method(v1::METHOD_FMM);
    *request->add_sources() = ToProto(SurfacePoint::AtVertex(static_cast<VertexId>(97 * i)));
  }
  std::unique_ptr<v1::GeodesicService::Stub> stub = StubFor(server->address());
  grpc::ClientContext context;
  std::unique_ptr<grpc::ClientReader<v1::BatchComputeChunk>> reader =
      stub->BatchCompute(&context, batch);
  const std::string line = WaitForCallLine(*server, "BatchCompute");
  ASSERT_FALSE(line.empty()) << server->Log();
  const std::size_t peak_rss = server->StatusBytes("VmHWM");
  EXPECT_NE(line.find("status=DEADLINE_EXCEEDED"), std::string::npos) << line;
  EXPECT_NE(line.find("the client read nothing for 4s (--idle-timeout)"), std::string::npos)
      << line;

  // The unbounded server held every result: kRequests x result_bytes over rss_before. The bound
  // is the two results in flight, the march of the next one, the chunk being written and gRPC's
  // copies of it, and 16 MiB of allocator and transport slack.
  const std::size_t bound = rss_before + 8 * result_bytes + (std::size_t{16} << 20);
  std::printf(
      "result %.2f MiB x %d; RSS before the batch %.1f MiB, peak %.1f MiB, bound %.1f MiB\n",
      MiB(result_bytes), kRequests, MiB(rss_before), MiB(peak_rss), MiB(bound));
  EXPECT_GT(kRequests * result_bytes, 2 * (bound - rss_before)) << "the batch is too small";
  EXPECT_LT(peak_rss, bound);

  // The client reads what reached it, then the status.
  int done = 0;
  for (v1::BatchComputeChunk chunk; reader->Read(&chunk);) done += chunk.done() ? 1 : 0;
  const grpc::Status status = reader->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
  EXPECT_NE(status.error_message().find("(--idle-timeout)"), std::string::npos)
      << status.error_message();
  EXPECT_LT(done, kRequests);
  // The server serves on.
  EXPECT_TRUE(client->ComputeDistance(query).ok());
}

// A ComputeDistance and a GetMeshGeometry whose client reads nothing are ended once a write has
// waited --idle-timeout, with DEADLINE_EXCEEDED naming the flag, which the client reads after the
// chunks that reached it. The client's receive window is held at its initial 64 KiB (no
// bandwidth probing), so neither 1.3 MB stream can finish into it unread.
TEST(ServiceProcessTest, UnreadDistanceAndGeometryStreamsEndAtTheIdleTimeout) {
  std::unique_ptr<ServerProcess> server = ServerProcess::Start({"--idle-timeout", "2"});
  ASSERT_NE(server, nullptr);
  std::unique_ptr<GeodesicClient> client = GeodesicClient::Connect(server->address());
  absl::StatusOr<v1::MeshInfo> info = client->UploadMesh(ShiftedHoledGrid(400, 0));
  ASSERT_TRUE(info.ok()) << info.status();

  grpc::ChannelArguments arguments;
  arguments.SetInt(GRPC_ARG_HTTP2_BDP_PROBE, 0);
  std::unique_ptr<v1::GeodesicService::Stub> stub = v1::GeodesicService::NewStub(
      grpc::CreateCustomChannel(server->address(), grpc::InsecureChannelCredentials(), arguments));
  v1::DistanceRequest request;
  request.set_mesh_id(info->mesh_id());
  request.set_method(v1::METHOD_FMM);
  *request.add_sources() = ToProto(SurfacePoint::AtVertex(0));
  grpc::ClientContext distance_context;
  std::unique_ptr<grpc::ClientReader<v1::DistanceChunk>> distance =
      stub->ComputeDistance(&distance_context, request);
  v1::GetMeshInfoRequest geometry_request;
  geometry_request.set_mesh_id(info->mesh_id());
  grpc::ClientContext geometry_context;
  std::unique_ptr<grpc::ClientReader<v1::MeshChunk>> geometry =
      stub->GetMeshGeometry(&geometry_context, geometry_request);

  for (const std::string rpc : {"ComputeDistance", "GetMeshGeometry"}) {
    const std::string line = WaitForCallLine(*server, rpc);
    ASSERT_FALSE(line.empty()) << server->Log();
    EXPECT_NE(line.find("status=DEADLINE_EXCEEDED"), std::string::npos) << line;
    EXPECT_NE(line.find("the client read nothing for 2s (--idle-timeout)"), std::string::npos)
        << line;
  }
  for (v1::DistanceChunk chunk; distance->Read(&chunk);) {
  }
  for (v1::MeshChunk chunk; geometry->Read(&chunk);) {
  }
  for (const grpc::Status& status : {distance->Finish(), geometry->Finish()}) {
    EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
    EXPECT_NE(status.error_message().find("(--idle-timeout)"), std::string::npos)
        << status.error_message();
  }
  // The server serves on.
  RemoteDistanceRequest query;
  query.mesh_id = info->mesh_id();
  query.sources = {SurfacePoint::AtVertex(0)};
  EXPECT_TRUE(client->ComputeDistance(query).ok());
}

// Many calls that each get a result and read none of it: the results held for them are bounded
// by --max-result-bytes, past which a call fails at once with RESOURCE_EXHAUSTED naming the
// flag, and the server's memory stays within that budget. Before, every such call held its
// field until --idle-timeout: 400 unread calls on a 50K-vertex mesh took the server from 35 to
// 192 MB, and the held bytes grow with the calls a client opens within one timeout.
TEST(ServiceProcessTest, UnreadResultStreamsHoldNoMoreThanTheResultBudget) {
  constexpr int kCalls = 140;
  constexpr std::size_t kBudget = std::size_t{8} << 20;
  // 160K vertices: a field of 1.28 MB, streamed in two chunks.
  GridServer grid;
  ASSERT_NO_FATAL_FAILURE(
      StartWithGrid({"--workers", "2", "--idle-timeout", "600", "--reference-cache-bytes", "64K",
                     "--max-result-bytes", "8M"},
                    400, &grid));
  const auto& [server, client, info, query, result_bytes, rss_before] = grid;

  std::unique_ptr<v1::GeodesicService::Stub> stub = StubFor(server->address());
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;  // one per call, kept with it
  std::vector<std::unique_ptr<grpc::ClientReader<v1::DistanceChunk>>> readers;
  for (int i = 0; i < kCalls; ++i) {
    v1::DistanceRequest request;
    request.set_mesh_id(info.mesh_id());
    request.set_method(v1::METHOD_FMM);
    *request.add_sources() = ToProto(SurfacePoint::AtVertex(static_cast<VertexId>(97 * i + 1)));
    contexts.push_back(std::make_unique<grpc::ClientContext>());
    readers.push_back(stub->ComputeDistance(contexts.back().get(), request));
  }
  // Each held result has at least result_bytes, so at most kBudget / result_bytes are held. A
  // call whose chunks the transport took whole finishes (status OK, its bytes in the client's
  // receive window, not the server); every other call is refused, each with a log line.
  const std::size_t max_held = kBudget / result_bytes;
  std::size_t refused_lines = 0;
  std::size_t finished_lines = 0;
  const auto count_lines = [&] {
    refused_lines = finished_lines = 0;
    std::istringstream in(server->Log());
    for (std::string line; std::getline(in, line);) {
      if (line.find("rpc=ComputeDistance") == std::string::npos) continue;
      refused_lines += line.find("status=RESOURCE_EXHAUSTED") != std::string::npos &&
                       line.find("--max-result-bytes") != std::string::npos;
      finished_lines += line.find("status=OK") != std::string::npos;
    }
    --finished_lines;  // the first query's
  };
  for (int wait = 0; wait < 2400 && refused_lines + finished_lines + max_held < kCalls; ++wait) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    count_lines();
  }
  const std::size_t peak_rss = server->StatusBytes("VmHWM");
  EXPECT_GE(refused_lines + finished_lines + max_held, static_cast<std::size_t>(kCalls))
      << server->Log();
  EXPECT_GT(refused_lines, 0u);

  // The budget, gRPC's copy of each held call's first chunk (at most max_held MiB), the chunks of
  // finished calls the transport may not have sent yet, the marches on the two workers and
  // 16 MiB of allocator and transport slack.
  const std::size_t bound = rss_before + kBudget + max_held * (std::size_t{1} << 20) +
                            (finished_lines + 4) * result_bytes + (std::size_t{16} << 20);
  std::printf(
      "result %.2f MiB x %d: %zu refused, %zu finished; RSS before %.1f MiB, peak %.1f MiB, "
      "bound %.1f MiB\n",
      MiB(result_bytes), kCalls, refused_lines, finished_lines, MiB(rss_before), MiB(peak_rss),
      MiB(bound));
  // Unbounded, every call not finished would hold its field.
  EXPECT_GT((kCalls - finished_lines) * result_bytes, 3 * (bound - rss_before) / 2)
      << "too few calls to tell";
  EXPECT_LT(peak_rss, bound);

  // Read now, each call either was refused, with the flag in its message, or streams its field.
  std::size_t refused_calls = 0;
  for (int i = 0; i < kCalls; ++i) {
    std::size_t values = 0;
    for (v1::DistanceChunk chunk; readers[i]->Read(&chunk);) {
      values += chunk.values_size();
    }
    const grpc::Status status = readers[i]->Finish();
    if (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      EXPECT_NE(status.error_message().find("of --max-result-bytes; retry later"),
                std::string::npos)
          << status.error_message();
      ++refused_calls;
    } else {
      EXPECT_TRUE(status.ok()) << status.error_message();
      EXPECT_EQ(values * sizeof(double), result_bytes);
    }
  }
  // A refused call's line is written once its status is on the way: wait for the last ones.
  for (int wait = 0; wait < 400 && refused_lines != refused_calls; ++wait) {
    count_lines();
    if (refused_lines != refused_calls) std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  EXPECT_EQ(refused_calls, refused_lines);
  // The held results were let go of with their calls: the server serves on.
  EXPECT_TRUE(client->ComputeDistance(query).ok());
}

// A file upload is refused once its bytes pass --max-upload-bytes, as they arrive, whether the
// header declares its size (refused on the header) or not (refused at the first message past
// the limit): the server never buffers more than the limit. Before, a server limited to 1000
// vertices buffered 300 MiB of comment lines (peak 643 MB) before parsing them. The default
// limit comes from --max-vertices (1 KiB per vertex, at least 1 MiB): 1 MiB here.
TEST(ServiceProcessTest, AFileUploadIsRefusedAsItsBytesPassTheUploadLimit) {
  constexpr std::size_t kChunkBytes = std::size_t{1} << 20;
  constexpr int kChunks = 64;  // 64 MiB of comments, were it all accepted
  std::unique_ptr<ServerProcess> server =
      ServerProcess::Start({"--workers", "1", "--max-vertices", "1000"});
  ASSERT_NE(server, nullptr);
  std::unique_ptr<GeodesicClient> client = GeodesicClient::Connect(server->address());
  ASSERT_TRUE(client->CheckHealth().ok());
  server->ResetPeakRss();
  const std::size_t idle_rss = server->StatusBytes("VmRSS");

  const std::string comments = [] {
    std::string line = "# " + std::string(77, 'c') + "\n";  // 80 bytes
    std::string chunk;
    while (chunk.size() + line.size() <= kChunkBytes) chunk += line;
    return chunk;
  }();
  // Declared: refused on the header.
  const absl::Status declared =
      client->UploadMeshBytes(std::string(2 * kChunkBytes, '#'), "obj").status();
  EXPECT_EQ(declared.code(), absl::StatusCode::kResourceExhausted) << declared;
  EXPECT_THAT(std::string(declared.message()),
              ::testing::HasSubstr("declares 2097152 bytes; the server accepts at most 1048576 "
                                   "(--max-upload-bytes)"));
  // Undeclared (size_bytes = 0): refused as the bytes arrive.
  std::unique_ptr<v1::GeodesicService::Stub> stub = StubFor(server->address());
  grpc::ClientContext context;
  v1::MeshInfo reply;
  std::unique_ptr<grpc::ClientWriter<v1::MeshChunk>> writer = stub->UploadMesh(&context, &reply);
  v1::MeshChunk chunk;
  chunk.mutable_header()->mutable_file()->set_format("obj");
  int sent = 0;
  for (; sent < kChunks; ++sent) {
    chunk.set_file_bytes(comments);
    if (!writer->Write(chunk)) break;
    chunk.Clear();
  }
  writer->WritesDone();
  const grpc::Status status = writer->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
  EXPECT_THAT(status.error_message(),
              ::testing::HasSubstr("exceeds the server's limit of 1048576 bytes "
                                   "(--max-upload-bytes)"));
  EXPECT_LT(sent, kChunks) << "the server took every message";
  const std::size_t peak_rss = server->StatusBytes("VmHWM");
  // What a refused upload may leave: its 1 MiB of bytes, the message being read and gRPC's
  // buffers, and allocator slack; the 64 MiB it sent would not fit.
  const std::size_t bound = idle_rss + (std::size_t{24} << 20);
  std::printf("idle RSS %.1f MiB, peak %.1f MiB, bound %.1f MiB; %d MiB written by the client\n",
              MiB(idle_rss), MiB(peak_rss), MiB(bound), sent);
  EXPECT_LT(peak_rss, bound);
  // A mesh within the limit still uploads.
  EXPECT_TRUE(client->UploadMesh(ShiftedHoledGrid(10, 0)).ok());
}

}  // namespace
}  // namespace geodesic::service
