// TLS (--tls-cert/--tls-key, client tls_ca_pem) and bearer-token authentication
// (--auth-token-file): who can talk to the server, the errors for bad files, and that tokens
// never reach the log or an error message. Certificates are made with openssl at test time
// (self-signed, subjectAltName localhost and 127.0.0.1, valid for two days).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <future>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "client/geodesic_client.h"
#include "common/auth_token.h"
#include "common/tls_files.h"
#include "core/file_bytes.h"
#include "gmock/gmock.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/geodesic_server.h"
#include "tests/analytic_meshes.h"
#include "tests/service_test_fixture.h"

namespace geodesic::service {
namespace {

using client::ClientOptions;
using client::GeodesicClient;
using client::RemoteDistanceRequest;
using test_support::MakeHoledGrid;
using test_support::TemporaryDirectory;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr char kToken[] = "s3cret-7f1c9a0d2e4b";
constexpr char kWrongToken[] = "wrong-a81b2c77d0e3";

// A self-signed certificate and its key; the certificate is also the CA a client trusts.
struct TestCertificate {
  std::string cert_file;
  std::string key_file;
};

TestCertificate MakeCertificate(const TemporaryDirectory& dir, const std::string& name) {
  TestCertificate certificate{dir / (name + ".crt"), dir / (name + ".key")};
  const std::string command =
      "openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 2"
      " -subj /CN=localhost -addext subjectAltName=DNS:localhost,IP:127.0.0.1"
      " -keyout " +
      certificate.key_file + " -out " + certificate.cert_file + " 2>/dev/null";
  EXPECT_EQ(std::system(command.c_str()), 0) << "openssl is needed to make test certificates";
  return certificate;
}

class ServiceSecurityTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TemporaryDirectory();
    server_cert_ = new TestCertificate(MakeCertificate(*dir_, "server"));
    other_cert_ = new TestCertificate(MakeCertificate(*dir_, "other"));
    ASSERT_TRUE(WriteFileBytes(*dir_ / "token", std::string("  ") + kToken + "\n").ok());
  }
  static void TearDownTestSuite() {
    delete server_cert_;
    delete other_cert_;
    delete dir_;
  }

  std::unique_ptr<GeodesicServer> Start(bool tls, bool auth) {
    ServerOptions options;
    options.listen_address = "127.0.0.1:0";
    options.workers = 2;
    if (tls) {
      options.tls_cert_file = server_cert_->cert_file;
      options.tls_key_file = server_cert_->key_file;
    }
    if (auth) options.auth_token_file = *dir_ / "token";
    options.log = &log_;
    absl::StatusOr<std::unique_ptr<GeodesicServer>> server = GeodesicServer::Start(options);
    EXPECT_TRUE(server.ok()) << server.status();
    return server.ok() ? *std::move(server) : nullptr;
  }

  // A client on 127.0.0.1:port (the certificate's IP name), TLS trusting `ca_file` when given.
  static std::unique_ptr<GeodesicClient> Client(const GeodesicServer& server,
                                                const std::string& ca_file,
                                                const std::string& token) {
    ClientOptions options;
    options.timeout = absl::Seconds(10);
    if (!ca_file.empty()) {
      absl::Status status = client::UseTlsCaFile(ca_file, &options);
      EXPECT_TRUE(status.ok()) << status;
    }
    options.auth_token = token;
    return GeodesicClient::Connect(server.address(), options);
  }

  // Every GeodesicService call once; their statuses in a fixed order.
  static std::vector<absl::Status> CallEveryMethod(GeodesicClient& client,
                                                   const std::string& mesh_id) {
    RemoteDistanceRequest request;
    request.mesh_id = mesh_id;
    request.sources = {SurfacePoint::AtVertex(0)};
    const std::vector<RemoteDistanceRequest> batch = {request};
    std::vector<absl::Status> statuses;
    statuses.push_back(client.UploadMesh(analytic::MakeGrid(3, 3, 1.0)).status());
    statuses.push_back(client.GetMeshInfo(mesh_id).status());
    statuses.push_back(client.ListMeshes().status());
    statuses.push_back(client.GetMeshGeometry(mesh_id).status());
    statuses.push_back(client.ComputeDistance(request).status());
    statuses.push_back(client.BatchCompute(batch).status());
    statuses.push_back(client.DeleteMesh(mesh_id).status());
    return statuses;
  }

  static TemporaryDirectory* dir_;
  static TestCertificate* server_cert_;
  static TestCertificate* other_cert_;
  std::ostringstream log_;
};

TemporaryDirectory* ServiceSecurityTest::dir_ = nullptr;
TestCertificate* ServiceSecurityTest::server_cert_ = nullptr;
TestCertificate* ServiceSecurityTest::other_cert_ = nullptr;

// ------------------------------------------------------------------------------------ TLS --

TEST_F(ServiceSecurityTest, ATlsServerAnswersAClientThatTrustsItsCertificate) {
  std::unique_ptr<GeodesicServer> server = Start(/*tls=*/true, /*auth=*/false);
  ASSERT_NE(server, nullptr);
  EXPECT_TRUE(server->uses_tls());
  std::unique_ptr<GeodesicClient> client = Client(*server, server_cert_->cert_file, "");
  absl::StatusOr<v1::MeshInfo> info = client->UploadMesh(MakeHoledGrid(12));
  ASSERT_TRUE(info.ok()) << info.status();
  RemoteDistanceRequest request;
  request.mesh_id = info->mesh_id();
  request.sources = {SurfacePoint::AtVertex(0)};
  EXPECT_TRUE(client->ComputeDistance(request).ok());
  EXPECT_EQ(client->CheckHealth().value_or(client::ServingStatus::kUnknown),
            client::ServingStatus::kServing);
}

TEST_F(ServiceSecurityTest, APlaintextClientCannotTalkToATlsServer) {
  std::unique_ptr<GeodesicServer> server = Start(/*tls=*/true, /*auth=*/false);
  ASSERT_NE(server, nullptr);
  std::unique_ptr<GeodesicClient> client = Client(*server, "", "");
  client::CallOptions call;
  call.timeout = absl::Seconds(3);
  const absl::Status status = client->CheckHealth("", call).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kUnavailable) << status;
  EXPECT_EQ(client->ListMeshes(call).status().code(), absl::StatusCode::kUnavailable);
}

TEST_F(ServiceSecurityTest, AClientThatTrustsAnotherCaIsRefused) {
  std::unique_ptr<GeodesicServer> server = Start(/*tls=*/true, /*auth=*/false);
  ASSERT_NE(server, nullptr);
  std::unique_ptr<GeodesicClient> client = Client(*server, other_cert_->cert_file, "");
  client::CallOptions call;
  call.timeout = absl::Seconds(3);
  const absl::Status status = client->ListMeshes(call).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kUnavailable) << status;
  // The server is fine: the right CA still works.
  EXPECT_TRUE(Client(*server, server_cert_->cert_file, "")->ListMeshes().ok());
}

TEST_F(ServiceSecurityTest, ATlsClientCannotTalkToAPlaintextServer) {
  std::unique_ptr<GeodesicServer> server = Start(/*tls=*/false, /*auth=*/false);
  ASSERT_NE(server, nullptr);
  client::CallOptions call;
  call.timeout = absl::Seconds(3);
  EXPECT_EQ(Client(*server, server_cert_->cert_file, "")->ListMeshes(call).status().code(),
            absl::StatusCode::kUnavailable);
}

TEST_F(ServiceSecurityTest, UnusableTlsFilesAreClearStartErrors) {
  ASSERT_TRUE(WriteFileBytes(*dir_ / "garbage.pem", "not a certificate\n").ok());
  struct Case {
    std::string cert, key;
    absl::StatusCode code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {*dir_ / "missing.crt", server_cert_->key_file, absl::StatusCode::kNotFound, "missing.crt"},
      {server_cert_->cert_file, *dir_ / "missing.key", absl::StatusCode::kNotFound, "missing.key"},
      {*dir_ / "garbage.pem", server_cert_->key_file, absl::StatusCode::kInvalidArgument,
       "holds no PEM certificate"},
      {server_cert_->cert_file, *dir_ / "garbage.pem", absl::StatusCode::kInvalidArgument,
       "holds no PEM private key"},
      {server_cert_->cert_file, other_cert_->key_file, absl::StatusCode::kInvalidArgument,
       "does not belong to the certificate"},
      {server_cert_->cert_file, "", absl::StatusCode::kInvalidArgument, "both"},
      {"", server_cert_->key_file, absl::StatusCode::kInvalidArgument, "both"},
  };
  for (const Case& c : cases) {
    ServerOptions options;
    options.listen_address = "127.0.0.1:0";
    options.tls_cert_file = c.cert;
    options.tls_key_file = c.key;
    absl::StatusOr<std::unique_ptr<GeodesicServer>> server = GeodesicServer::Start(options);
    ASSERT_FALSE(server.ok()) << c.cert << " " << c.key;
    EXPECT_EQ(server.status().code(), c.code) << server.status();
    EXPECT_THAT(std::string(server.status().message()), HasSubstr(c.message));
    // Key material never appears in the message.
    EXPECT_THAT(std::string(server.status().message()), Not(HasSubstr("BEGIN")));
  }
  ClientOptions options;
  EXPECT_EQ(client::UseTlsCaFile(*dir_ / "garbage.pem", &options).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(client::UseTlsCaFile(*dir_ / "missing.crt", &options).code(),
            absl::StatusCode::kNotFound);
  EXPECT_FALSE(options.use_tls);
}

// ----------------------------------------------------------------------------------- auth --

TEST_F(ServiceSecurityTest, EveryServiceCallWithoutAValidTokenIsUnauthenticated) {
  std::unique_ptr<GeodesicServer> server = Start(/*tls=*/false, /*auth=*/true);
  ASSERT_NE(server, nullptr);
  const std::string mesh_id(32, 'a');
  for (const std::string& token : {std::string(), std::string(kWrongToken),
                                   std::string(kToken) + "x", std::string(kToken).substr(1)}) {
    std::unique_ptr<GeodesicClient> client = Client(*server, "", token);
    const std::vector<absl::Status> statuses = CallEveryMethod(*client, mesh_id);
    ASSERT_EQ(statuses.size(), 7u);
    for (std::size_t i = 0; i < statuses.size(); ++i) {
      EXPECT_EQ(statuses[i].code(), absl::StatusCode::kUnauthenticated)
          << "call " << i << " with token '" << token << "': " << statuses[i];
      EXPECT_THAT(std::string(statuses[i].message()),
                  HasSubstr(token.empty() ? "requires a bearer token" : "not valid"));
    }
    // Health stays open for probes and load balancers.
    EXPECT_EQ(client->CheckHealth().value_or(client::ServingStatus::kUnknown),
              client::ServingStatus::kServing);
  }
  EXPECT_EQ(server->stats().uploads, 0u);
  EXPECT_EQ(server->stats().computes, 0u);
}

TEST_F(ServiceSecurityTest, TheRightTokenIsServedEverywhere) {
  std::unique_ptr<GeodesicServer> server = Start(/*tls=*/false, /*auth=*/true);
  ASSERT_NE(server, nullptr);
  // The file held the token with surrounding whitespace; the client sends it trimmed.
  std::unique_ptr<GeodesicClient> client = Client(*server, "", kToken);
  absl::StatusOr<v1::MeshInfo> info = client->UploadMesh(MakeHoledGrid(12));
  ASSERT_TRUE(info.ok()) << info.status();
  const std::vector<absl::Status> statuses = CallEveryMethod(*client, info->mesh_id());
  for (std::size_t i = 0; i < statuses.size(); ++i) {
    EXPECT_TRUE(statuses[i].ok()) << "call " << i << ": " << statuses[i];
  }
}

TEST_F(ServiceSecurityTest, AnAuthorizationThatIsNotABearerTokenIsUnauthenticated) {
  std::unique_ptr<GeodesicServer> server = Start(/*tls=*/false, /*auth=*/true);
  ASSERT_NE(server, nullptr);
  std::unique_ptr<v1::GeodesicService::Stub> stub = v1::GeodesicService::NewStub(
      grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials()));
  for (const std::string& value : {std::string("Basic ") + kToken, std::string(kToken),
                                   std::string("Bearer"), std::string("bearer ") + kToken}) {
    grpc::ClientContext context;
    context.AddMetadata("authorization", value);
    v1::ListMeshesResponse response;
    const grpc::Status status = stub->ListMeshes(&context, v1::ListMeshesRequest(), &response);
    if (value == std::string("bearer ") + kToken) {
      // The scheme is case-insensitive (RFC 6750 uses the HTTP auth-scheme rules).
      EXPECT_TRUE(status.ok()) << status.error_message();
      continue;
    }
    EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAUTHENTICATED) << value;
    EXPECT_THAT(status.error_message(), HasSubstr("not of the form 'Bearer <token>'")) << value;
  }
}

TEST_F(ServiceSecurityTest, TokensNeverAppearInTheLogOrInErrorMessages) {
  std::unique_ptr<GeodesicServer> server = Start(/*tls=*/true, /*auth=*/true);
  ASSERT_NE(server, nullptr);
  std::vector<absl::Status> statuses;
  for (const char* token : {kToken, kWrongToken}) {
    std::unique_ptr<GeodesicClient> client = Client(*server, server_cert_->cert_file, token);
    absl::StatusOr<v1::MeshInfo> info = client->UploadMesh(MakeHoledGrid(10));
    statuses.push_back(info.status());
    const std::vector<absl::Status> more =
        CallEveryMethod(*client, info.ok() ? info->mesh_id() : std::string(32, 'b'));
    statuses.insert(statuses.end(), more.begin(), more.end());
  }
  server->Shutdown();  // every log line is written
  const std::string log = log_.str();
  EXPECT_THAT(log, HasSubstr("status=UNAUTHENTICATED"));
  EXPECT_THAT(log, HasSubstr("rpc=ComputeDistance"));
  EXPECT_THAT(log, HasSubstr("status=OK"));
  for (const char* token : {kToken, kWrongToken}) {
    EXPECT_THAT(log, Not(HasSubstr(token)));
    for (const absl::Status& status : statuses) {
      EXPECT_THAT(std::string(status.message()), Not(HasSubstr(token)));
    }
  }
}

TEST_F(ServiceSecurityTest, UnusableTokenFilesAreClearStartErrors) {
  ASSERT_TRUE(WriteFileBytes(*dir_ / "empty-token", " \n\t\n").ok());
  ASSERT_TRUE(WriteFileBytes(*dir_ / "two-words", "two words\n").ok());
  const std::vector<std::pair<std::string, std::string>> cases = {
      {*dir_ / "empty-token", "is empty"},
      {*dir_ / "two-words", "inside the token"},
      {*dir_ / "no-such-token", "no-such-token"},
  };
  for (const auto& [file, message] : cases) {
    ServerOptions options;
    options.listen_address = "127.0.0.1:0";
    options.auth_token_file = file;
    absl::StatusOr<std::unique_ptr<GeodesicServer>> server = GeodesicServer::Start(options);
    ASSERT_FALSE(server.ok()) << file;
    EXPECT_THAT(std::string(server.status().message()), HasSubstr(message));
    EXPECT_THAT(std::string(server.status().message()), Not(HasSubstr("two words")));
  }
}

TEST(ConstantTimeEqualsTest, EqualOnlyForTheSameBytes) {
  EXPECT_TRUE(ConstantTimeEquals("abc", "abc"));
  EXPECT_TRUE(ConstantTimeEquals("", ""));
  EXPECT_FALSE(ConstantTimeEquals("abd", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("ab", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("abcd", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("abc", ""));
  EXPECT_FALSE(ConstantTimeEquals(std::string("ab\0", 3), "ab"));
}

// A FIFO (or any file that is not a regular file) given as a token or TLS file is a clear start
// error at once: reading it would block the start until something writes to it.
TEST_F(ServiceSecurityTest, AFifoAsATokenOrTlsFileIsAClearStartErrorWithoutBlocking) {
  const std::string fifo = *dir_ / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  struct Case {
    std::string token, cert, key;
  };
  const std::vector<Case> cases = {
      {fifo, "", ""},
      {"", fifo, server_cert_->key_file},
      {"", server_cert_->cert_file, fifo},
  };
  for (const Case& c : cases) {
    ServerOptions options;
    options.listen_address = "127.0.0.1:0";
    options.auth_token_file = c.token;
    options.tls_cert_file = c.cert;
    options.tls_key_file = c.key;
    std::future<absl::StatusOr<std::unique_ptr<GeodesicServer>>> started =
        std::async(std::launch::async, [&options] { return GeodesicServer::Start(options); });
    if (started.wait_for(std::chrono::seconds(20)) != std::future_status::ready) {
      ADD_FAILURE() << "the start blocks on the FIFO";
      // A writer that closes at once gives the blocked reader end of file.
      const int writer = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
      if (writer >= 0) ::close(writer);
    }
    absl::StatusOr<std::unique_ptr<GeodesicServer>> server = started.get();
    ASSERT_FALSE(server.ok()) << c.token << c.cert << c.key;
    EXPECT_EQ(server.status().code(), absl::StatusCode::kInvalidArgument) << server.status();
    EXPECT_THAT(std::string(server.status().message()), HasSubstr("not a regular file"));
    EXPECT_THAT(std::string(server.status().message()), HasSubstr(fifo));
  }
}

}  // namespace
}  // namespace geodesic::service
