// TLS on the gRPC port, end to end through the client library: a TLS server
// answers clients that trust its CA and refuses plaintext and clients that
// trust another CA; with a client CA it also refuses clients without a
// certificate it signed. Bad TLS files fail the start (or the client's set-up)
// with a message naming the flag and the file. Certificates are made for the
// run by tests/make_test_certs.sh (openssl).
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "client/client.h"
#include "client/tls_credentials.h"
#include "gtest/gtest.h"
#include "server/tls_credentials.h"
#include "tests/server/test_util.h"

namespace stylemotion::server {
namespace {

namespace fs = std::filesystem;
using client::ClientTlsFiles;
using client::MakeChannelCredentials;
using client::StyleMotionClient;

class TlsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // In the test's working directory, which is its own in each build tree.
    certs_ = new fs::path(fs::current_path() / "certs");
    fs::remove_all(*certs_);
    const char* source = std::getenv("STYLEMOTION_SOURCE_DIR");
    ASSERT_NE(source, nullptr) << "run through ctest";
    const std::string command = absl::StrCat(
        "bash ", source, "/tests/make_test_certs.sh ", certs_->string());
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*certs_);
    delete certs_;
  }
  static std::string Cert(const std::string& name) {
    return (*certs_ / name).string();
  }

  // A server with these TLS files on a free loopback port.
  static std::unique_ptr<AnimationServer> StartServer(
      const ServerTlsFiles& tls) {
    ServerOptions options;
    options.address = "127.0.0.1:0";
    options.tls = tls;
    std::unique_ptr<ModelRegistry> registry = testing::LoadModels();
    if (registry == nullptr) return nullptr;
    absl::StatusOr<std::unique_ptr<AnimationServer>> server =
        AnimationServer::Start(options, std::move(registry));
    EXPECT_TRUE(server.ok()) << server.status();
    return server.ok() ? *std::move(server) : nullptr;
  }
  static ServerTlsFiles ServerFiles(bool require_client_cert = false) {
    return {Cert("server.pem"),
            Cert("server.key"),
            require_client_cert ? Cert("ca.pem") : ""};
  }

  // ListModels through the client library with these client TLS files.
  static absl::Status List(int port,
                           const ClientTlsFiles& tls,
                           const std::string& server_name = "") {
    absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> credentials =
        MakeChannelCredentials(tls);
    if (!credentials.ok()) return credentials.status();
    client::ClientOptions options;
    options.rpc_timeout = absl::Seconds(5);
    options.credentials = *credentials;
    options.tls_server_name = server_name;
    StyleMotionClient client(absl::StrCat("127.0.0.1:", port), options);
    return client.ListModels().status();
  }

  static void ExpectRefused(const absl::Status& status,
                            const std::string& why) {
    EXPECT_EQ(status.code(), absl::StatusCode::kUnavailable) << status;
    EXPECT_TRUE(absl::StrContains(status.message(), why))
        << status << "\n(expected: " << why << ")";
  }

  static fs::path* certs_;
};

fs::path* TlsTest::certs_ = nullptr;

TEST_F(TlsTest, ATlsServerAnswersClientsThatTrustItsCa) {
  std::unique_ptr<AnimationServer> server = StartServer(ServerFiles());
  ASSERT_NE(server, nullptr);
  ClientTlsFiles trusting;
  trusting.ca_file = Cert("ca.pem");
  EXPECT_TRUE(List(server->port(), trusting).ok());

  // A stream, too.
  absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> credentials =
      MakeChannelCredentials(trusting);
  ASSERT_TRUE(credentials.ok()) << credentials.status();
  testing::SessionCall call(grpc::CreateChannel(
      absl::StrCat("127.0.0.1:", server->port()), *credentials));
  ASSERT_TRUE(
      call.Write(testing::OpenRequest("march", v1::PACING_AS_FAST_AS_READ, 3)));
  v1::Frame frame;
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(call.ReadFrame(&frame));
  EXPECT_TRUE(call.Finish().ok());

  // Plaintext gets no answer (the server closes the socket), and a client
  // that trusts another CA refuses the server's certificate (gRPC 1.51's
  // words; the checks are of why, not only that, the connection failed).
  ExpectRefused(List(server->port(), {}), "Socket closed");
  ExpectRefused(List(server->port(), {true, Cert("other_ca.pem"), "", ""}),
                "certificate verify failed");
}

TEST_F(TlsTest, AChainFileAndAnOlderKeyFormatServeToo) {
  std::unique_ptr<AnimationServer> server =
      StartServer({Cert("server_chain.pem"), Cert("server_ec.key"), ""});
  ASSERT_NE(server, nullptr);
  EXPECT_TRUE(List(server->port(), {true, Cert("ca.pem"), "", ""}).ok());
}

TEST_F(TlsTest, TheServerMustCarryTheNameTheClientConnectsTo) {
  // A certificate for elsewhere.example only, reached at 127.0.0.1.
  std::unique_ptr<AnimationServer> server =
      StartServer({Cert("elsewhere.pem"), Cert("elsewhere.key"), ""});
  ASSERT_NE(server, nullptr);
  const ClientTlsFiles trusting{true, Cert("ca.pem"), "", ""};
  ExpectRefused(List(server->port(), trusting),
                "Peer name 127.0.0.1 is not in peer certificate");
  EXPECT_TRUE(List(server->port(), trusting, "elsewhere.example").ok());
}

TEST_F(TlsTest, MutualTlsRefusesClientsWithoutACertificateItsCaSigned) {
  std::unique_ptr<AnimationServer> server =
      StartServer(ServerFiles(/*require_client_cert=*/true));
  ASSERT_NE(server, nullptr);
  const std::string ca = Cert("ca.pem");
  EXPECT_TRUE(
      List(server->port(), {true, ca, Cert("client.pem"), Cert("client.key")})
          .ok());
  for (const ClientTlsFiles& refused :
       {ClientTlsFiles{true, ca, "", ""},
        ClientTlsFiles{
            true, ca, Cert("other_client.pem"), Cert("other_client.key")}}) {
    ExpectRefused(List(server->port(), refused), "Socket closed");
  }
}

TEST_F(TlsTest, BadServerTlsFilesFailTheStartNamingTheFlag) {
  struct Case {
    ServerTlsFiles files;
    absl::StatusCode code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{Cert("server.pem"), "", ""},
       absl::StatusCode::kInvalidArgument,
       "--tls_cert_file and --tls_key_file go together"},
      {{"", Cert("server.key"), ""},
       absl::StatusCode::kInvalidArgument,
       "--tls_cert_file and --tls_key_file go together"},
      {{"", "", Cert("ca.pem")},
       absl::StatusCode::kInvalidArgument,
       "--tls_client_ca_file needs --tls_cert_file"},
      {{Cert("absent.pem"), Cert("server.key"), ""},
       absl::StatusCode::kNotFound,
       "--tls_cert_file: cannot open"},
      {{Cert("not_pem.txt"), Cert("server.key"), ""},
       absl::StatusCode::kInvalidArgument,
       "--tls_cert_file: " + Cert("not_pem.txt") + " holds no PEM certificate"},
      {{Cert("server.pem"), Cert("server.pem"), ""},
       absl::StatusCode::kInvalidArgument,
       "--tls_key_file: " + Cert("server.pem") + " holds no PEM private key"},
      {{Cert("server.pem"), Cert("server.key"), Cert("server.key")},
       absl::StatusCode::kInvalidArgument,
       "--tls_client_ca_file: " + Cert("server.key") +
           " holds no PEM CA certificate"},
      {{Cert("server.pem"), *certs_, ""},
       absl::StatusCode::kInvalidArgument,
       "is not a regular file"},
      {{Cert("corrupt.pem"), Cert("server.key"), ""},
       absl::StatusCode::kInvalidArgument,
       "--tls_cert_file: " + Cert("corrupt.pem") +
           " holds a PEM certificate that does not parse"},
      {{Cert("server.pem"), Cert("client.key"), ""},
       absl::StatusCode::kInvalidArgument,
       "--tls_key_file: " + Cert("client.key") +
           " is not the key of the first certificate in --tls_cert_file"},
      {{Cert("server.pem"), Cert("server_encrypted.key"), ""},
       absl::StatusCode::kInvalidArgument,
       "--tls_key_file: " + Cert("server_encrypted.key") + " is encrypted"},
      {{Cert("server.pem"), Cert("server.key"), Cert("corrupt.pem")},
       absl::StatusCode::kInvalidArgument,
       "--tls_client_ca_file: " + Cert("corrupt.pem") +
           " holds a PEM CA certificate that does not parse"},
  };
  for (const Case& c : cases) {
    const absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> made =
        MakeServerCredentials(c.files);
    ASSERT_FALSE(made.ok()) << c.message;
    EXPECT_EQ(made.status().code(), c.code) << made.status();
    EXPECT_TRUE(absl::StrContains(made.status().message(), c.message))
        << made.status();
    // The server refuses to start with them.
    ServerOptions options;
    options.address = "127.0.0.1:0";
    options.tls = c.files;
    EXPECT_FALSE(AnimationServer::Start(options, testing::LoadModels()).ok());
  }
}

TEST_F(TlsTest, BadClientTlsFilesAreRefusedBeforeConnecting) {
  const std::vector<std::pair<ClientTlsFiles, std::string>> cases = {
      {{false, "", Cert("client.pem"), ""},
       "--tls_cert_file and --tls_key_file go together"},
      {{false, Cert("absent.pem"), "", ""}, "--tls_ca_file: cannot open"},
      {{false, Cert("not_pem.txt"), "", ""},
       "--tls_ca_file: " + Cert("not_pem.txt") +
           " holds no PEM CA certificate"},
      {{false, Cert("ca.pem"), Cert("client.pem"), Cert("client.pem")},
       "--tls_key_file: " + Cert("client.pem") + " holds no PEM private key"},
      {{false, Cert("ca.pem"), Cert("client.pem"), Cert("server.key")},
       "--tls_key_file: " + Cert("server.key") +
           " is not the key of the first certificate in --tls_cert_file"},
      {{false,
        Cert("ca.pem"),
        Cert("server.pem"),
        Cert("server_encrypted.key")},
       "is encrypted"},
  };
  for (const auto& [files, message] : cases) {
    const absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> made =
        MakeChannelCredentials(files);
    ASSERT_FALSE(made.ok()) << message;
    EXPECT_TRUE(absl::StrContains(made.status().message(), message))
        << made.status();
  }
  // No TLS asked for: plaintext credentials.
  EXPECT_TRUE(MakeChannelCredentials({}).ok());
}

}  // namespace
}  // namespace stylemotion::server
