// The gRPC server around AnimationServiceImpl: listening port, message limits,
// the standard health and reflection services, and an orderly shutdown. main.cc
// fills ServerOptions from flags; tests start it in-process on port 0.
#ifndef STYLEMOTION_SERVER_SERVER_H_
#define STYLEMOTION_SERVER_SERVER_H_

#include <grpcpp/server.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "server/connection_guard.h"
#include "server/memory_trimmer.h"
#include "server/metrics_http.h"
#include "server/model_registry.h"
#include "server/service.h"
#include "server/tls_credentials.h"

namespace stylemotion::server {

// One generation thread per core (std::thread::hardware_concurrency, at least
// 1).
int DefaultGenerationThreads();

struct ServerOptions {
  std::string address =
      "127.0.0.1:50051";  // host:port; port 0 picks a free one
  std::string models_dir;
  int max_sessions = 64;
  int64_t max_frames_per_session = 30 * 3600;
  double idle_timeout_seconds = 60;
  int worker_threads = 2;               // Bake workers
  int64_t max_message_bytes = 4 << 20;  // both directions
  double max_bake_seconds = 30;
  int outbox_frames =
      8;  // frames a session may queue before generation is held back
  // Threads that step each tick's batches (shards, scheduler.h).
  int generation_threads = DefaultGenerationThreads();
  // Generate real-time frames up to this many frame periods before they are
  // due (scheduler.h); 0: when due.
  int lookahead_frames = 3;
  // Most Gibbs iterations per frame a streaming session may ask for: every
  // tick steps all sessions together, so one session's long chains would make
  // every other session late. Bakes run on their own workers and may ask for
  // up to 10000.
  int max_session_gibbs_iterations = 300;
  // Crowds: most characters one Session stream may add (each also counts
  // against max_sessions).
  int max_characters_per_stream = 16;
  // Hostile clients. Session streams at once, opened or not (more are
  // refused with RESOURCE_EXHAUSTED at once); how long a stream may take to
  // send `open`; concurrent streams per connection (HTTP/2
  // SETTINGS_MAX_CONCURRENT_STREAMS); and the memory gRPC may use for all
  // connections and calls (its resource quota: reads stall, then calls fail,
  // beyond it).
  int max_streams = 512;
  double open_timeout_seconds = 5;
  int max_streams_per_connection = 256;
  int64_t memory_quota_mb = 128;
  // Plaintext: RST_STREAM frames one connection may send a second before it
  // gets GOAWAY and is closed (connection_guard.h); 0: no guard, gRPC
  // listens itself. TLS connections are not guarded.
  int max_stream_resets_per_second = 200;
  // Admission by headroom (admission.h): a real-time session is refused
  // (RESOURCE_EXHAUSTED, retry pushback) when the measured step time says
  // the tick would be over this fraction with it; 0: off.
  double admission_target = 0.8;
  // Tenants: a file of "TENANT TOKEN" lines (tenant_tokens.h); empty: no
  // bearer tokens. Required, or mutual TLS, to listen beyond loopback, unless
  // allow_unauthenticated says so.
  std::string auth_tokens_file;
  // GOAWAY a connection this long after it opened (0: never), so long-lived
  // clients reconnect and spread over new replicas; its streams get
  // max_connection_age_grace_seconds to end.
  double max_connection_age_seconds = 0;
  double max_connection_age_grace_seconds = 30;
  int max_sessions_per_tenant = 0;  // Session streams per tenant; 0: any
  int max_bakes_per_tenant = 0;  // bakes running or queued per tenant; 0: any
  bool allow_unauthenticated = false;
  // HTTP/2 keepalive. The server pings a connection that has been quiet this
  // long (a paused session, an idle channel) and drops it when the ping is not
  // answered within keepalive_timeout_seconds, so a client that vanished
  // without closing its socket frees its session before the idle timeout.
  double keepalive_seconds = 30;
  double keepalive_timeout_seconds = 10;
  // The shortest interval at which clients may ping a quiet connection.
  // gRPC's default is 5 minutes, and a client that pings more often (engine
  // plugins often ping every 10-30 s to keep NAT mappings open) is cut off with
  // GOAWAY "too_many_pings" after two such pings.
  double min_client_ping_seconds = 10;
  // host:port of an HTTP listener for GET /metrics (Prometheus text format,
  // metrics.h); empty: none. Port 0 picks a free one (metrics_port()).
  std::string metrics_address;
  // TLS on the gRPC port (tls_credentials.h); all empty: plaintext.
  ServerTlsFiles tls;
};

// INVALID_ARGUMENT naming the option (as its flag), the value and the rule.
absl::Status Validate(const ServerOptions& options);

// The ServiceOptions that `options` and the hosted models imply.
ServiceOptions MakeServiceOptions(const ServerOptions& options,
                                  const ModelRegistry& registry);

class AnimationServer {
 public:
  // Validates `options`, builds and starts the server. UNAVAILABLE when the
  // address cannot be bound; ServerCredentialsSource::Create's errors for bad
  // TLS files.
  static absl::StatusOr<std::unique_ptr<AnimationServer>> Start(
      const ServerOptions& options, std::unique_ptr<ModelRegistry> registry);
  ~AnimationServer();  // Shutdown(5 s) unless done

  AnimationServer(const AnimationServer&) = delete;
  AnimationServer& operator=(const AnimationServer&) = delete;

  // SIGTERM's first step: health NOT_SERVING, new sessions and bakes refused
  // with UNAVAILABLE, and the open sessions go on until they end or `drain`
  // has passed (then Shutdown ends them with UNAVAILABLE, telling the client
  // to resume elsewhere). Returns the sessions still open.
  int Drain(absl::Duration drain);

  int port() const { return port_; }
  // The /metrics listener's port; 0 without --metrics_address.
  int metrics_port() const;
  AnimationServiceImpl& service() { return *service_; }
  // The models hosted now (a reload replaces them).
  std::shared_ptr<const ModelRegistry> models() const {
    return service_->models();
  }

  // Loads --models_dir again (ModelRegistry::Reload; main.cc on SIGHUP) and
  // hosts the result: new and changed model files are served to new sessions,
  // removed ones are no longer offered, and open sessions and bakes go on with
  // the model they started with. On an error (the directory is gone or holds
  // nothing loadable) the hosted models stay as they were. FAILED_PRECONDITION
  // for a server started without a models_dir.
  absl::StatusOr<ModelLoadSummary> ReloadModels();

  // Reads the TLS files again (ServerCredentialsSource::Reload; main.cc on
  // SIGHUP): when they pass the start's checks, handshakes from within a
  // second on use them and open streams go on; otherwise the certificate in
  // use stays. Returns the certificate's summary ("CN=..., valid until ...").
  // FAILED_PRECONDITION for a plaintext server.
  absl::StatusOr<std::string> ReloadTls();
  // SIGHUP: reads --auth_tokens_file again (the tokens in use stay on an
  // error); how many tokens are known. FAILED_PRECONDITION without one.
  absl::StatusOr<int> ReloadTokens();
  bool has_tokens() const { return tokens_ != nullptr; }
  bool tls() const { return tls_->tls(); }
  // "CN=..., valid until ..."; empty for plaintext.
  std::string tls_certificate() const { return tls_->certificate_summary(); }

  // Health NOT_SERVING, no new sessions or bakes, open streams end with
  // UNAVAILABLE "server shutting down", then grpc::Server::Shutdown with
  // `grace` as deadline (calls still running then are cancelled) and Wait.
  // Idempotent.
  void Shutdown(absl::Duration grace);

 private:
  absl::Status StartGuard(const ServerOptions& options);
  absl::Status StartMetrics(const ServerOptions& options);
  AnimationServer() = default;

  std::string models_dir_;
  double tick_fps_ = 0;  // the scheduler's tick rate: the most a model may run
  absl::Mutex reload_mu_;  // one reload at a time
  std::atomic<int64_t> reloads_ok_{0}, reloads_failed_{0};
  std::atomic<int64_t> model_files_failed_{0};
  std::atomic<int64_t> tls_reloads_ok_{0}, tls_reloads_failed_{0};
  // Before server_, so it outlives the gRPC server that handshakes with it.
  std::unique_ptr<ServerCredentialsSource> tls_;
  std::unique_ptr<AnimationServiceImpl> service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
  std::atomic<bool> shut_down_{false};
  std::atomic<bool> draining_{false};
  // Last, so it is destroyed first: its scrapes read service_.
  std::unique_ptr<MetricsHttpServer> metrics_;
  std::shared_ptr<TenantTokens> tokens_;  // null without --auth_tokens_file
  std::unique_ptr<MemoryTrimmer> memory_trimmer_;
  // Plaintext only: the listener in front of gRPC (connection_guard.h). It
  // stops accepting at Shutdown and closes its connections after gRPC's.
  std::unique_ptr<ConnectionGuard> guard_;
  // guard_ for the service's peer names, set once the guard runs (its thread
  // may hand a connection over before guard_ is assigned).
  std::atomic<ConnectionGuard*> peer_guard_{nullptr};
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_SERVER_H_
