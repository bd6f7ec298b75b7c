// TLS on the gRPC port, end to end through the client library: a TLS server
// answers clients that trust its CA and refuses plaintext and clients that
// trust another CA; with a client CA it also refuses clients without a
// certificate it signed. Bad TLS files fail the start (or the client's set-up)
// with a message naming the flag and the file. Renewed files are taken on
// ReloadTls (SIGHUP) without dropping open streams; files that fail the checks
// then keep the certificate in use. Certificates are made for the run by
// tests/make_test_certs.sh (openssl).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "client/client.h"
#include "client/tls_credentials.h"
#include "gtest/gtest.h"
#include "server/tls_credentials.h"
#include "tests/server/test_util.h"
// After the headers that use Eigen: resolv.h, which it includes, defines _res.
#include "httplib.h"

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
    return {Cert("server.pem"), Cert("server.key"),
            require_client_cert ? Cert("ca.pem") : ""};
  }

  // ListModels through the client library with these client TLS files.
  static absl::Status List(int port, const ClientTlsFiles& tls,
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

  // The operator's copies of TLS files, which a test renews in place.
  static fs::path LiveDir() {
    const fs::path dir = fs::current_path() / "live";
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
  }
  static void Install(const std::string& cert_name, const fs::path& to) {
    fs::copy_file(*certs_ / cert_name, to,
                  fs::copy_options::overwrite_existing);
  }

  // The certificate's notAfter in Unix seconds, from the openssl command.
  static int64_t OpensslNotAfter(const std::string& pem) {
    const std::string command =
        absl::StrCat("date -u -d \"$(openssl x509 -noout -enddate -in ", pem,
                     " | cut -d= -f2)\" +%s");
    FILE* pipe = popen(command.c_str(), "r");
    if (pipe == nullptr) return -1;
    char buffer[64] = {};
    const bool read = std::fgets(buffer, sizeof(buffer), pipe) != nullptr;
    pclose(pipe);
    int64_t seconds = -1;
    if (!read ||
        !absl::SimpleAtoi(absl::StripAsciiWhitespace(buffer), &seconds)) {
      return -1;
    }
    return seconds;
  }

  // A stream over TLS that trusts `ca`, which has read a few frames.
  static std::unique_ptr<testing::SessionCall> OpenStream(
      int port, const std::string& ca) {
    absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> credentials =
        MakeChannelCredentials({true, ca, "", ""});
    EXPECT_TRUE(credentials.ok()) << credentials.status();
    if (!credentials.ok()) return nullptr;
    auto call = std::make_unique<testing::SessionCall>(
        grpc::CreateChannel(absl::StrCat("127.0.0.1:", port), *credentials));
    EXPECT_TRUE(
        call->Write(testing::OpenRequest("march", v1::PACING_AS_FAST_AS_READ)));
    v1::Frame frame;
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(call->ReadFrame(&frame));
    return call;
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
        ClientTlsFiles{true, ca, Cert("other_client.pem"),
                       Cert("other_client.key")}}) {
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
      // It parses and its key matches, but gRPC's TLS would fail every
      // handshake with it.
      {{Cert("weak.pem"), Cert("weak.key"), ""},
       absl::StatusCode::kInvalidArgument,
       "--tls_cert_file: " + Cert("weak.pem") +
           " (with --tls_key_file): OpenSSL's TLS refuses its certificate: ee "
           "key too small"},
  };
  for (const Case& c : cases) {
    const absl::StatusOr<std::unique_ptr<ServerCredentialsSource>> made =
        ServerCredentialsSource::Create(c.files);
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

TEST_F(TlsTest, RenewedFilesServeNewConnectionsWhileOpenStreamsGoOn) {
  const fs::path live = LiveDir();
  Install("server.pem", live / "server.pem");
  Install("server.key", live / "server.key");
  std::unique_ptr<AnimationServer> server = StartServer(
      {(live / "server.pem").string(), (live / "server.key").string(), ""});
  ASSERT_NE(server, nullptr);
  EXPECT_TRUE(absl::StrContains(server->tls_certificate(), "CN=server"))
      << server->tls_certificate();
  std::unique_ptr<testing::SessionCall> open =
      OpenStream(server->port(), Cert("ca.pem"));
  ASSERT_NE(open, nullptr);

  // The renewal is signed by another CA, so a client can tell which
  // certificate it got.
  Install("renewed.pem", live / "server.pem");
  Install("renewed.key", live / "server.key");
  absl::StatusOr<std::string> reloaded = server->ReloadTls();
  ASSERT_TRUE(reloaded.ok()) << reloaded.status();
  EXPECT_TRUE(absl::StrContains(*reloaded, "CN=renewed")) << *reloaded;
  EXPECT_TRUE(absl::StrContains(*reloaded, "valid until")) << *reloaded;
  EXPECT_EQ(server->tls_certificate(), *reloaded);
  const ClientTlsFiles trusting_renewal{true, Cert("other_ca.pem"), "", ""};
  EXPECT_TRUE(testing::WaitFor(
      [&] { return List(server->port(), trusting_renewal).ok(); },
      absl::Seconds(10 * kTlsRefreshSeconds)));
  ExpectRefused(List(server->port(), {true, Cert("ca.pem"), "", ""}),
                "certificate verify failed");

  // The stream opened before the renewal goes on, on its connection.
  v1::Frame frame;
  for (int i = 0; i < 30; ++i) ASSERT_TRUE(open->ReadFrame(&frame)) << i;
  open->Cancel();
  open->Finish();
}

TEST_F(TlsTest, FilesThatFailTheChecksKeepTheCertificateInUse) {
  const fs::path live = LiveDir();
  Install("server.pem", live / "server.pem");
  Install("server.key", live / "server.key");
  ServerOptions options;
  options.address = "127.0.0.1:0";
  options.metrics_address = "127.0.0.1:0";
  options.tls = {(live / "server.pem").string(), (live / "server.key").string(),
                 ""};
  absl::StatusOr<std::unique_ptr<AnimationServer>> started =
      AnimationServer::Start(options, testing::LoadModels());
  ASSERT_TRUE(started.ok()) << started.status();
  AnimationServer& server = **started;
  const std::string in_use = server.tls_certificate();

  // Half a renewal (the certificate copied, not yet its key), a certificate
  // that does not parse, and no certificate at all: each is refused with the
  // start's message and changes nothing.
  Install("renewed.pem", live / "server.pem");
  absl::StatusOr<std::string> reloaded = server.ReloadTls();
  ASSERT_FALSE(reloaded.ok());
  EXPECT_TRUE(absl::StrContains(
      reloaded.status().message(),
      "is not the key of the first certificate in --tls_cert_file"))
      << reloaded.status();
  Install("corrupt.pem", live / "server.pem");
  reloaded = server.ReloadTls();
  ASSERT_FALSE(reloaded.ok());
  EXPECT_TRUE(absl::StrContains(reloaded.status().message(),
                                "holds a PEM certificate that does not parse"))
      << reloaded.status();
  fs::remove(live / "server.pem");
  reloaded = server.ReloadTls();
  ASSERT_FALSE(reloaded.ok());
  EXPECT_EQ(reloaded.status().code(), absl::StatusCode::kNotFound)
      << reloaded.status();
  // A certificate that parses and matches its key but that TLS refuses.
  Install("weak.pem", live / "server.pem");
  Install("weak.key", live / "server.key");
  reloaded = server.ReloadTls();
  ASSERT_FALSE(reloaded.ok());
  EXPECT_TRUE(absl::StrContains(reloaded.status().message(),
                                "OpenSSL's TLS refuses its certificate"))
      << reloaded.status();
  EXPECT_EQ(server.tls_certificate(), in_use);

  // Past the watcher's next look, the first certificate still serves.
  absl::SleepFor(absl::Seconds(kTlsRefreshSeconds) + absl::Milliseconds(500));
  EXPECT_TRUE(List(server.port(), {true, Cert("ca.pem"), "", ""}).ok());

  // The whole renewal then goes through; the metrics count both outcomes.
  Install("renewed.pem", live / "server.pem");
  Install("renewed.key", live / "server.key");
  ASSERT_TRUE(server.ReloadTls().ok());
  httplib::Client metrics("127.0.0.1", server.metrics_port());
  httplib::Result scrape = metrics.Get("/metrics");
  ASSERT_TRUE(scrape) << httplib::to_string(scrape.error());
  for (const char* line : {"stylemotion_tls_reloads_ok_total 1\n",
                           "stylemotion_tls_reloads_failed_total 4\n"}) {
    EXPECT_TRUE(absl::StrContains(scrape->body, line)) << line;
  }
  // The expiry gauge is the renewed certificate's notAfter, as openssl's
  // command line reads it.
  const std::string expiry_line =
      absl::StrCat("stylemotion_tls_certificate_expiry_timestamp_seconds ",
                   OpensslNotAfter(Cert("renewed.pem")), "\n");
  EXPECT_TRUE(absl::StrContains(scrape->body, expiry_line)) << expiry_line;
}

TEST_F(TlsTest, AMutualTlsServerTakesARenewedClientCa) {
  const fs::path live = LiveDir();
  Install("ca.pem", live / "client_ca.pem");
  std::unique_ptr<AnimationServer> server =
      StartServer({Cert("server.pem"), Cert("server.key"),
                   (live / "client_ca.pem").string()});
  ASSERT_NE(server, nullptr);
  const std::string ca = Cert("ca.pem");
  const ClientTlsFiles first_client{true, ca, Cert("client.pem"),
                                    Cert("client.key")};
  const ClientTlsFiles other_client{true, ca, Cert("other_client.pem"),
                                    Cert("other_client.key")};
  EXPECT_TRUE(List(server->port(), first_client).ok());
  ExpectRefused(List(server->port(), other_client), "Socket closed");
  // A client connected before the renewal, on one channel.
  absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> credentials =
      MakeChannelCredentials(first_client);
  ASSERT_TRUE(credentials.ok()) << credentials.status();
  client::ClientOptions connected_options;
  connected_options.credentials = *credentials;
  StyleMotionClient connected(absl::StrCat("127.0.0.1:", server->port()),
                              connected_options);
  ASSERT_TRUE(connected.ListModels().ok());

  Install("other_ca.pem", live / "client_ca.pem");
  ASSERT_TRUE(server->ReloadTls().ok());
  EXPECT_TRUE(
      testing::WaitFor([&] { return List(server->port(), other_client).ok(); },
                       absl::Seconds(10 * kTlsRefreshSeconds)));
  ExpectRefused(List(server->port(), first_client), "Socket closed");
  // Its connection was authenticated before, and stays (docs/OPERATIONS.md:
  // revoking a client's access takes a restart).
  EXPECT_TRUE(connected.ListModels().ok());
}

TEST_F(TlsTest, APlaintextServerHasNoTlsToReload) {
  std::unique_ptr<AnimationServer> server = StartServer({});
  ASSERT_NE(server, nullptr);
  EXPECT_FALSE(server->tls());
  EXPECT_EQ(server->ReloadTls().status().code(),
            absl::StatusCode::kFailedPrecondition);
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
      {{false, Cert("ca.pem"), Cert("server.pem"),
        Cert("server_encrypted.key")},
       "is encrypted"},
      {{false, Cert("ca.pem"), Cert("weak.pem"), Cert("weak.key")},
       "OpenSSL's TLS refuses its certificate: ee key too small"},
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
