#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/server_credentials.h>
#include <grpcpp/server_builder.h>

#include <algorithm>
#include <cmath>
#include <thread>
#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "common/config_error.h"
#include "common/log.h"
#include "common/status_macros.h"
#include "grpcpp/resource_quota.h"
#include "grpcpp/server_posix.h"
#include "server/metrics.h"

namespace stylemotion::server {
namespace {

constexpr char kServiceName[] = "stylemotion.v1.AnimationService";
// How often freed heap memory goes back to the system (memory_trimmer.h).
constexpr double kMemoryTrimSeconds = 5;

// host:port on 127.0.0.0/8, localhost or [::1].
bool IsLoopbackAddress(const std::string& address) {
  const std::string host = address.substr(0, address.rfind(':'));
  return absl::StartsWith(host, "127.") || host == "localhost" ||
         host == "[::1]";
}

absl::Status Violation(const std::string& flag, const std::string& value,
                       const std::string& rule) {
  return ConfigurationError(absl::StrCat("--", flag), value,
                            absl::StrCat("--", flag, " ", rule));
}

}  // namespace

int DefaultGenerationThreads() {
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

namespace {

// The integer flags and their ranges.
absl::Status ValidateCounts(const ServerOptions& o) {
  struct Range {
    const char* name;
    int64_t value, low, high;
    const char* note;  // "": none
  };
  constexpr int64_t kMillion = 1 << 20;
  for (const Range& r : {
           Range{"max_sessions", o.max_sessions, 1, 100000, ""},
           Range{"worker_threads", o.worker_threads, 1, 256, ""},
           Range{"outbox_frames", o.outbox_frames, 1, 1024, ""},
           Range{"generation_threads", o.generation_threads, 1, 256, ""},
           Range{"max_session_gibbs_iterations", o.max_session_gibbs_iterations,
                 1, kMaxGibbsIterations, ""},
           Range{"max_streams", o.max_streams, 1, kMillion, ""},
           Range{"max_streams_per_connection", o.max_streams_per_connection, 1,
                 kMillion, ""},
           Range{"max_stream_resets_per_second", o.max_stream_resets_per_second,
                 0, kMillion, "0: no connection guard"},
           Range{"max_sessions_per_tenant", o.max_sessions_per_tenant, 0,
                 kMillion, "0: no per-tenant limit"},
           Range{"max_bakes_per_tenant", o.max_bakes_per_tenant, 0, kMillion,
                 "0: no per-tenant limit"},
           Range{"memory_quota_mb", o.memory_quota_mb, 16, kMillion, ""},
           Range{"max_characters_per_stream", o.max_characters_per_stream, 0,
                 4096, ""},
       }) {
    if (r.value < r.low || r.value > r.high) {
      return Violation(
          r.name, absl::StrCat(r.value),
          absl::StrCat("in [", r.low, ", ", r.high, "]",
                       *r.note ? absl::StrCat(" (", r.note, ")") : ""));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status Validate(const ServerOptions& o) {
  if (o.address.empty()) return Violation("address", "''", "is host:port");
  if (absl::Status counts = ValidateCounts(o); !counts.ok()) return counts;
  if (o.max_frames_per_session < 1) {
    return Violation("max_frames_per_session",
                     absl::StrCat(o.max_frames_per_session), ">= 1");
  }
  if (!std::isfinite(o.idle_timeout_seconds) || o.idle_timeout_seconds <= 0) {
    return Violation("idle_timeout_seconds",
                     absl::StrCat(o.idle_timeout_seconds), "> 0 and finite");
  }
  if (o.max_message_bytes < 4096 || o.max_message_bytes > (int64_t{1} << 30)) {
    return Violation("max_message_bytes", absl::StrCat(o.max_message_bytes),
                     "in [4096, 2^30]");
  }
  if (!std::isfinite(o.max_bake_seconds) || o.max_bake_seconds <= 0) {
    return Violation("max_bake_seconds", absl::StrCat(o.max_bake_seconds),
                     "> 0 and finite");
  }
  if (!(o.open_timeout_seconds > 0 && o.open_timeout_seconds <= 3600)) {
    return Violation("open_timeout_seconds",
                     absl::StrCat(o.open_timeout_seconds), "in (0, 3600]");
  }
  if (!IsLoopbackAddress(o.address) && o.auth_tokens_file.empty() &&
      o.tls.client_ca_file.empty() && !o.allow_unauthenticated) {
    return Violation("address", o.address,
                     "beyond loopback needs --auth_tokens_file or mutual TLS "
                     "(--tls_client_ca_file); --allow_unauthenticated accepts "
                     "anyone");
  }
  if (!(o.max_connection_age_seconds >= 0 &&
        o.max_connection_age_seconds <= 7 * 86400)) {
    return Violation("max_connection_age_seconds",
                     absl::StrCat(o.max_connection_age_seconds),
                     "in [0, 604800] (0: never)");
  }
  if (!(o.max_connection_age_grace_seconds >= 0 &&
        o.max_connection_age_grace_seconds <= 86400)) {
    return Violation("max_connection_age_grace_seconds",
                     absl::StrCat(o.max_connection_age_grace_seconds),
                     "in [0, 86400]");
  }
  if (!(o.admission_target >= 0 && o.admission_target <= 1)) {
    return Violation("admission_target", absl::StrCat(o.admission_target),
                     "in [0, 1] (0: off)");
  }
  struct Interval {
    const char* name;
    double seconds;
  };
  for (const Interval& i :
       {Interval{"keepalive_seconds", o.keepalive_seconds},
        Interval{"keepalive_timeout_seconds", o.keepalive_timeout_seconds},
        Interval{"min_client_ping_seconds", o.min_client_ping_seconds}}) {
    if (!(i.seconds >= 0.1 && i.seconds <= 86400)) {
      return Violation(i.name, absl::StrCat(i.seconds), "in [0.1, 86400]");
    }
  }
  // Frames generated ahead wait in the outbox; leave the client room to lag.
  if (o.lookahead_frames < 0 || o.lookahead_frames > 30 ||
      o.lookahead_frames >= o.outbox_frames) {
    return Violation("lookahead_frames", absl::StrCat(o.lookahead_frames),
                     absl::StrCat("in [0, 30] and below --outbox_frames (",
                                  o.outbox_frames, ")"));
  }
  if (absl::Status tls = ValidateTlsFlags(o.tls); !tls.ok()) return tls;
  return absl::OkStatus();
}

ServiceOptions MakeServiceOptions(const ServerOptions& o,
                                  const ModelRegistry& registry) {
  ServiceOptions s;
  s.scheduler.max_sessions = o.max_sessions;
  s.scheduler.max_frames_per_session =
      static_cast<uint64_t>(o.max_frames_per_session);
  s.scheduler.idle_timeout = absl::Seconds(o.idle_timeout_seconds);
  s.scheduler.tick = absl::Seconds(1.0 / registry.max_fps());
  s.scheduler.generation_threads = o.generation_threads;
  s.scheduler.lookahead_frames = o.lookahead_frames;
  s.outbox.frame_capacity = o.outbox_frames;
  s.bake_workers = o.worker_threads;
  s.bake_queue = 2 * o.worker_threads;
  s.max_bake = absl::Seconds(o.max_bake_seconds);
  s.max_message_bytes = o.max_message_bytes;
  s.max_session_gibbs_iterations = o.max_session_gibbs_iterations;
  s.max_characters_per_stream = o.max_characters_per_stream;
  s.max_streams = o.max_streams;
  s.scheduler.open_timeout = absl::Seconds(o.open_timeout_seconds);
  s.scheduler.admission_target = o.admission_target;
  s.max_sessions_per_tenant = o.max_sessions_per_tenant;
  s.max_bakes_per_tenant = o.max_bakes_per_tenant;
  return s;
}

namespace {

// With tokens, /metrics wants one of them too ("Authorization: Bearer ...").
std::function<bool(const std::string&)> MetricsAuthorizer(
    std::shared_ptr<TenantTokens> tokens) {
  if (tokens == nullptr) return nullptr;
  return [tokens](const std::string& authorization) {
    return tokens
        ->Authenticate(authorization.empty()
                           ? std::nullopt
                           : std::optional<absl::string_view>(authorization))
        .ok();
  };
}

// The channel arguments of every connection: message and memory bounds,
// streams per connection, keepalive.
void ConfigureBuilder(const ServerOptions& options,
                      grpc::ServerBuilder* builder_out) {
  grpc::ServerBuilder& builder = *builder_out;
  // gRPC sets SO_REUSEPORT by default, so a second server started on a port
  // already served would start too and take half the new connections; this
  // makes it fail with "cannot listen" instead.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  // Hostile clients: gRPC's memory for every connection and call, and the
  // streams one connection may have open.
  grpc::ResourceQuota quota("stylemotion");
  quota.Resize(static_cast<size_t>(options.memory_quota_mb) << 20);
  builder.SetResourceQuota(quota);
  builder.AddChannelArgument(GRPC_ARG_MAX_CONCURRENT_STREAMS,
                             options.max_streams_per_connection);
  builder.SetMaxReceiveMessageSize(static_cast<int>(options.max_message_bytes));
  builder.SetMaxSendMessageSize(static_cast<int>(options.max_message_bytes));
  const auto milliseconds = [](double seconds) {
    return static_cast<int>(std::llround(seconds * 1000));
  };
  if (options.max_connection_age_seconds > 0) {
    builder.AddChannelArgument(
        GRPC_ARG_MAX_CONNECTION_AGE_MS,
        milliseconds(options.max_connection_age_seconds));
    builder.AddChannelArgument(
        GRPC_ARG_MAX_CONNECTION_AGE_GRACE_MS,
        milliseconds(options.max_connection_age_grace_seconds));
  }
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS,
                             milliseconds(options.keepalive_seconds));
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS,
                             milliseconds(options.keepalive_timeout_seconds));
  // Idle channels (no call open) are pinged too: a client between sessions
  // that vanished holds a connection otherwise.
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  // The server's own pings are not limited to two between data frames (a
  // paused session sends none for minutes).
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MAX_PINGS_WITHOUT_DATA, 0);
  builder.AddChannelArgument(
      GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS,
      milliseconds(options.min_client_ping_seconds));
}

}  // namespace

absl::StatusOr<std::unique_ptr<AnimationServer>> AnimationServer::Start(
    const ServerOptions& options, std::unique_ptr<ModelRegistry> registry) {
  RETURN_IF_ERROR(Validate(options));
  if (registry == nullptr)
    return absl::InvalidArgumentError("no model registry");
  absl::StatusOr<std::unique_ptr<ServerCredentialsSource>> tls =
      ServerCredentialsSource::Create(options.tls);
  if (!tls.ok()) return tls.status();
  std::unique_ptr<AnimationServer> server(new AnimationServer());
  server->tls_ = *std::move(tls);
  server->models_dir_ = options.models_dir;
  server->tick_fps_ = registry->max_fps();
  ServiceOptions service_options = MakeServiceOptions(options, *registry);
  if (!options.auth_tokens_file.empty()) {
    absl::StatusOr<std::unique_ptr<TenantTokens>> tokens =
        TenantTokens::Load(options.auth_tokens_file);
    if (!tokens.ok()) return tokens.status();
    server->tokens_ = *std::move(tokens);
    service_options.tokens = server->tokens_;
  } else if (!IsLoopbackAddress(options.address) &&
             options.tls.client_ca_file.empty()) {
    LogWarning("listening on ", options.address,
               " without bearer tokens or mutual TLS "
               "(--allow_unauthenticated): anyone who reaches it may use it");
  }
  AnimationServer* self = server.get();
  service_options.peer_name = [self](const std::string& peer) {
    const ConnectionGuard* guard = self->peer_guard_.load();
    return guard == nullptr ? peer : guard->PeerOf(peer);
  };
  server->service_ = std::make_unique<AnimationServiceImpl>(std::move(registry),
                                                            service_options);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  // Plaintext connections go through the connection guard (rapid resets),
  // which listens itself; TLS ones straight to gRPC.
  const bool guarded =
      !server->tls_->tls() && options.max_stream_resets_per_second > 0;
  if (!guarded) {
    builder.AddListeningPort(options.address, server->tls_->credentials(),
                             &server->port_);
  }
  ConfigureBuilder(options, &builder);
  builder.RegisterService(server->service_.get());
  server->server_ = builder.BuildAndStart();
  if (server->server_ != nullptr && guarded) {
    if (absl::Status guard = server->StartGuard(options); !guard.ok()) {
      server->server_->Shutdown();
      server->service_->Shutdown();
      return guard;
    }
  }
  if (server->server_ == nullptr || server->port_ == 0) {
    server->service_->Shutdown();
    return absl::UnavailableError(absl::StrCat(
        "cannot listen on --address = ", options.address,
        options.tls.cert_file.empty() ? ""
                                      : " with TLS (gRPC's log says why)"));
  }
  grpc::HealthCheckServiceInterface* health =
      server->server_->GetHealthCheckService();
  if (health != nullptr) {
    health->SetServingStatus(true);
    health->SetServingStatus(kServiceName, true);
  }
  server->memory_trimmer_ =
      std::make_unique<MemoryTrimmer>(absl::Seconds(kMemoryTrimSeconds));
  if (!options.metrics_address.empty()) {
    if (absl::Status metrics = server->StartMetrics(options); !metrics.ok()) {
      server->Shutdown(absl::ZeroDuration());
      return metrics;
    }
  }
  return server;
}

absl::Status AnimationServer::StartGuard(const ServerOptions& options) {
  grpc::Server* grpc_server = server_.get();
  ConnectionGuardOptions guard_options;
  guard_options.max_stream_resets_per_second =
      options.max_stream_resets_per_second;
  // Room for a few messages of the largest size gRPC accepts.
  guard_options.max_message_bytes_in_flight = std::max<uint64_t>(
      uint64_t{64} << 20, 4 * static_cast<uint64_t>(options.max_message_bytes));
  absl::StatusOr<std::unique_ptr<ConnectionGuard>> guard =
      ConnectionGuard::Start(options.address, guard_options,
                             [grpc_server](int fd) {
                               grpc::AddInsecureChannelFromFd(grpc_server, fd);
                             });
  if (!guard.ok()) return guard.status();
  guard_ = *std::move(guard);
  peer_guard_.store(guard_.get());
  port_ = guard_->port();
  return absl::OkStatus();
}

absl::Status AnimationServer::StartMetrics(const ServerOptions& options) {
  AnimationServer* self = this;
  const int max_sessions = options.max_sessions;
  const int max_streams = options.max_streams;
  absl::StatusOr<std::unique_ptr<MetricsHttpServer>> metrics =
      MetricsHttpServer::Start(
          options.metrics_address,
          [self, max_sessions, max_streams] {
            ServerMetrics m;
            m.scheduler = self->service_->stats();
            m.max_sessions = max_sessions;
            m.bakes_ok = self->service_->bakes_ok();
            m.bakes_refused_headroom = self->service_->bakes_refused_headroom();
            m.bakes_failed = self->service_->bakes_failed();
            m.serving = !self->shut_down_ && !self->draining_;
            m.models_hosted =
                static_cast<int>(self->service_->models()->models().size());
            m.reloads_ok = self->reloads_ok_.load();
            m.reloads_failed = self->reloads_failed_.load();
            m.model_files_failed = self->model_files_failed_.load();
            m.streams_open = self->service_->streams_open();
            m.max_streams = max_streams;
            m.streams_refused = self->service_->streams_refused();
            m.connections_refused = self->guard_ == nullptr
                                        ? 0
                                        : self->guard_->connections_refused();
            m.tls_reloads_ok = self->tls_reloads_ok_.load();
            m.tls_reloads_failed = self->tls_reloads_failed_.load();
            m.tls_certificate_expiry_unix_seconds =
                self->tls_->certificate_expiry_unix_seconds();
            const StreamLatencies& latencies =
                self->service_->stream_latencies();
            m.frame_lateness = latencies.frame_lateness.Read();
            m.time_to_first_frame = latencies.time_to_first_frame.Read();
            m.style_update_delay = latencies.style_update_delay.Read();
            return ToPrometheusText(m);
          },
          MetricsAuthorizer(tokens_));
  if (!metrics.ok()) return metrics.status();
  metrics_ = *std::move(metrics);
  return absl::OkStatus();
}

absl::StatusOr<int> AnimationServer::ReloadTokens() {
  if (tokens_ == nullptr) {
    return absl::FailedPreconditionError("no --auth_tokens_file to reload");
  }
  return tokens_->Reload();
}

absl::StatusOr<ModelLoadSummary> AnimationServer::ReloadModels() {
  if (models_dir_.empty()) {
    return absl::FailedPreconditionError(
        "the server was started without a models_dir to reload");
  }
  absl::MutexLock lock(&reload_mu_);
  ModelLoadSummary summary;
  absl::StatusOr<std::unique_ptr<ModelRegistry>> reloaded =
      ModelRegistry::Reload(*service_->models(), models_dir_, tick_fps_,
                            &summary);
  if (!reloaded.ok()) {
    ++reloads_failed_;
    return reloaded.status();
  }
  service_->ReplaceModels(*std::move(reloaded));
  ++reloads_ok_;
  model_files_failed_ += static_cast<int64_t>(summary.skipped.size() +
                                              summary.kept_after_error.size());
  return summary;
}

absl::StatusOr<std::string> AnimationServer::ReloadTls() {
  if (!tls_->tls()) return tls_->Reload();  // its FAILED_PRECONDITION
  absl::StatusOr<std::string> reloaded = tls_->Reload();  // serialised
  ++(reloaded.ok() ? tls_reloads_ok_ : tls_reloads_failed_);
  return reloaded;
}

int AnimationServer::metrics_port() const {
  return metrics_ == nullptr ? 0 : metrics_->port();
}

AnimationServer::~AnimationServer() { Shutdown(absl::Seconds(5)); }

int AnimationServer::Drain(absl::Duration drain) {
  if (server_ == nullptr || shut_down_) return 0;
  draining_ = true;
  if (grpc::HealthCheckServiceInterface* health =
          server_->GetHealthCheckService()) {
    health->SetServingStatus(false);
  }
  service_->StartDraining(drain);
  LogInfo("draining: ", service_->active_sessions(),
          " open sessions may run for up to ", absl::FormatDuration(drain),
          " (--drain_seconds); new ones are refused");
  const absl::Time end = absl::Now() + drain;
  while (service_->active_sessions() > 0 && absl::Now() < end) {
    absl::SleepFor(absl::Milliseconds(50));
  }
  return service_->active_sessions();
}

void AnimationServer::Shutdown(absl::Duration grace) {
  if (shut_down_) return;
  shut_down_ = true;
  if (server_ == nullptr) return;
  if (grpc::HealthCheckServiceInterface* health =
          server_->GetHealthCheckService()) {
    health->SetServingStatus(false);
  }
  const int open = service_->active_sessions();
  if (guard_ != nullptr) guard_->StopAccepting();
  service_->Shutdown();
  LogInfo("shutting down: ended ", open, " open sessions with UNAVAILABLE");
  server_->Shutdown(absl::ToChronoTime(absl::Now() + grace));
  server_->Wait();
}

}  // namespace stylemotion::server
