// stylemotion-server: hosts the models of --models_dir over gRPC.
//
//   stylemotion-server --models_dir=models/trained --address=127.0.0.1:50051
//
// SIGTERM or SIGINT: health turns NOT_SERVING, new sessions are refused, open
// streams end with UNAVAILABLE "server shutting down", and the process exits 0
// within --shutdown_grace_seconds plus a moment.
//
// SIGHUP: loads --models_dir again (AnimationServer::ReloadModels): new and
// changed model files are served to new sessions, removed ones are withdrawn,
// open sessions keep their model; one log line says what changed. With TLS it
// also reads the certificate, key and client CA files again: renewed files
// that pass the start's checks serve new connections within a second, open
// ones go on, and files that fail keep the certificate in use.
#include <pthread.h>
#include <signal.h>

#include <cstdio>
#include <memory>
#include <string>

#include "absl/flags/flag.h"
#include "absl/strings/str_cat.h"
#include "absl/time/time.h"
#include "common/config_error.h"
#include "common/log.h"
#include "common/program_usage.h"
#include "server/model_registry.h"
#include "server/server.h"

ABSL_FLAG(std::string, address, "127.0.0.1:50051",
          "host:port to listen on (port 0 picks a free port, logged at start)");
ABSL_FLAG(std::string, models_dir, "models/trained",
          "directory whose *.smm model files are hosted");
ABSL_FLAG(int, max_sessions, 64,
          "live sessions at once; more get RESOURCE_EXHAUSTED");
ABSL_FLAG(
    int64_t, max_frames_per_session, 30 * 3600,
    "frames a session or bake may generate (open.frame_limit is capped to it)");
ABSL_FLAG(
    double, idle_timeout_seconds, 60,
    "end a session (DEADLINE_EXCEEDED) whose client sent nothing and read "
    "nothing for this long");
ABSL_FLAG(int, worker_threads, 2,
          "threads that run Bake requests; twice as many bakes may wait for "
          "one, and more are refused with RESOURCE_EXHAUSTED");
ABSL_FLAG(int64_t, max_message_bytes, 4 << 20,
          "largest gRPC message received or sent, in bytes");
ABSL_FLAG(double, max_bake_seconds, 30, "wall-time limit of one Bake");
ABSL_FLAG(
    int, outbox_frames, 8,
    "frames a session may queue for its client before generation is held back");
ABSL_FLAG(int, generation_threads,
          stylemotion::server::DefaultGenerationThreads(),
          "threads that generate frames: each tick's due sessions of a model "
          "are split into this many batches, one per thread (default: one per "
          "core)");
ABSL_FLAG(
    int, lookahead_frames, 3,
    "generate real-time frames up to this many frame periods before they "
    "are due and send each at its due time, so lateness excludes the step "
    "time and a slow tick uses up buffered frames; style updates, pauses "
    "and closes then take effect this many frames later (0: generate "
    "each frame when due)");
ABSL_FLAG(int, max_session_gibbs_iterations, 300,
          "most Gibbs iterations per frame a streaming session may ask for "
          "(open.gibbs_iterations; more get OUT_OF_RANGE): all sessions are "
          "stepped together, so long chains would make every session late");
ABSL_FLAG(int, max_characters_per_stream, 16,
          "most characters one Session stream may add (add_character; each "
          "also counts against --max_sessions); more get "
          "KIND_CHARACTER_REJECTED");
ABSL_FLAG(int, max_streams, 512,
          "Session streams at once, opened or not; more are refused with "
          "RESOURCE_EXHAUSTED at once");
ABSL_FLAG(double, open_timeout_seconds, 5,
          "end a Session stream (DEADLINE_EXCEEDED) that sends no `open` "
          "within this long");
ABSL_FLAG(int, max_streams_per_connection, 256,
          "concurrent streams one connection may have (HTTP/2 "
          "SETTINGS_MAX_CONCURRENT_STREAMS)");
ABSL_FLAG(int64_t, memory_quota_mb, 128,
          "memory gRPC may use for all connections and calls (its resource "
          "quota); beyond it reads stall and calls fail");
ABSL_FLAG(int, max_stream_resets_per_second, 200,
          "plaintext: stream resets one connection may send a second before "
          "it gets GOAWAY and is closed (the rapid-reset attack); 0: off");
ABSL_FLAG(double, admission_target, 0.8,
          "refuse a real-time session (RESOURCE_EXHAUSTED, retry pushback) "
          "when the measured step time says the tick would be over this "
          "fraction with it; 0: only --max_sessions");
ABSL_FLAG(std::string, auth_tokens_file, "",
          "a file of \"TENANT TOKEN\" lines: every RPC but the health check "
          "needs \"authorization: Bearer TOKEN\" (and /metrics the same "
          "header); read again on SIGHUP");
ABSL_FLAG(int, max_sessions_per_tenant, 0,
          "Session streams one tenant may hold at once (0: no limit)");
ABSL_FLAG(int, max_bakes_per_tenant, 0,
          "bakes one tenant may have running or waiting at once (0: no "
          "limit)");
ABSL_FLAG(bool, allow_unauthenticated, false,
          "listen beyond loopback without bearer tokens or mutual TLS "
          "(anyone who reaches the port may use it)");
ABSL_FLAG(double, max_connection_age_seconds, 0,
          "GOAWAY a connection this long after it opened, so clients "
          "reconnect and spread over new replicas (0: never)");
ABSL_FLAG(double, max_connection_age_grace_seconds, 30,
          "after that GOAWAY, how long the connection's streams may run on");
ABSL_FLAG(double, keepalive_seconds, 30,
          "ping a connection that has been quiet this long (HTTP/2 keepalive)");
ABSL_FLAG(double, keepalive_timeout_seconds, 10,
          "drop a connection whose keepalive ping is not answered in this "
          "long, ending its sessions");
ABSL_FLAG(double, min_client_ping_seconds, 10,
          "shortest interval at which clients may send keepalive pings on a "
          "quiet connection (more often: GOAWAY too_many_pings)");
ABSL_FLAG(std::string, metrics_address, "",
          "host:port for GET /metrics in the Prometheus text format, e.g. "
          "127.0.0.1:9464 (empty: no metrics listener)");
ABSL_FLAG(std::string, tls_cert_file, "",
          "PEM certificate chain for TLS on --address (with --tls_key_file; "
          "empty: plaintext)");
ABSL_FLAG(std::string, tls_key_file, "", "PEM private key of --tls_cert_file");
ABSL_FLAG(std::string, tls_client_ca_file, "",
          "PEM CA certificates: require every client to present a certificate "
          "they signed (mutual TLS; needs --tls_cert_file)");
ABSL_FLAG(double, drain_seconds, 10,
          "on SIGTERM/SIGINT, health goes NOT_SERVING and new sessions are "
          "refused; open sessions run on for up to this long before they end "
          "with UNAVAILABLE (resume elsewhere)");
ABSL_FLAG(
    double, shutdown_grace_seconds, 5,
    "on SIGTERM/SIGINT, how long calls get to end before they are cancelled");

namespace stylemotion::server {
namespace {

// The server's options from the flags (validated by the caller).
ServerOptions OptionsFromFlags() {
  ServerOptions options;
  options.address = absl::GetFlag(FLAGS_address);
  options.models_dir = absl::GetFlag(FLAGS_models_dir);
  options.max_sessions = absl::GetFlag(FLAGS_max_sessions);
  options.max_frames_per_session = absl::GetFlag(FLAGS_max_frames_per_session);
  options.idle_timeout_seconds = absl::GetFlag(FLAGS_idle_timeout_seconds);
  options.worker_threads = absl::GetFlag(FLAGS_worker_threads);
  options.max_message_bytes = absl::GetFlag(FLAGS_max_message_bytes);
  options.max_bake_seconds = absl::GetFlag(FLAGS_max_bake_seconds);
  options.outbox_frames = absl::GetFlag(FLAGS_outbox_frames);
  options.generation_threads = absl::GetFlag(FLAGS_generation_threads);
  options.lookahead_frames = absl::GetFlag(FLAGS_lookahead_frames);
  options.max_session_gibbs_iterations =
      absl::GetFlag(FLAGS_max_session_gibbs_iterations);
  options.max_characters_per_stream =
      absl::GetFlag(FLAGS_max_characters_per_stream);
  options.max_streams = absl::GetFlag(FLAGS_max_streams);
  options.open_timeout_seconds = absl::GetFlag(FLAGS_open_timeout_seconds);
  options.max_streams_per_connection =
      absl::GetFlag(FLAGS_max_streams_per_connection);
  options.memory_quota_mb = absl::GetFlag(FLAGS_memory_quota_mb);
  options.admission_target = absl::GetFlag(FLAGS_admission_target);
  options.auth_tokens_file = absl::GetFlag(FLAGS_auth_tokens_file);
  options.max_connection_age_seconds =
      absl::GetFlag(FLAGS_max_connection_age_seconds);
  options.max_connection_age_grace_seconds =
      absl::GetFlag(FLAGS_max_connection_age_grace_seconds);
  options.max_sessions_per_tenant =
      absl::GetFlag(FLAGS_max_sessions_per_tenant);
  options.max_bakes_per_tenant = absl::GetFlag(FLAGS_max_bakes_per_tenant);
  options.allow_unauthenticated = absl::GetFlag(FLAGS_allow_unauthenticated);
  options.max_stream_resets_per_second =
      absl::GetFlag(FLAGS_max_stream_resets_per_second);
  options.keepalive_seconds = absl::GetFlag(FLAGS_keepalive_seconds);
  options.keepalive_timeout_seconds =
      absl::GetFlag(FLAGS_keepalive_timeout_seconds);
  options.min_client_ping_seconds =
      absl::GetFlag(FLAGS_min_client_ping_seconds);
  options.metrics_address = absl::GetFlag(FLAGS_metrics_address);
  options.tls.cert_file = absl::GetFlag(FLAGS_tls_cert_file);
  options.tls.key_file = absl::GetFlag(FLAGS_tls_key_file);
  options.tls.client_ca_file = absl::GetFlag(FLAGS_tls_client_ca_file);
  return options;
}

int Run() {
  const ServerOptions options = OptionsFromFlags();
  const double grace = absl::GetFlag(FLAGS_shutdown_grace_seconds);
  if (absl::Status s = Validate(options); !s.ok()) {
    LogError(s.message());
    return 2;
  }
  const double drain = absl::GetFlag(FLAGS_drain_seconds);
  if (!(drain >= 0) || drain > 3600) {
    LogError(ConfigurationError("--drain_seconds", absl::StrCat(drain),
                                "--drain_seconds in [0, 3600]")
                 .message());
    return 2;
  }
  if (!(grace >= 0) || grace > 600) {
    LogError(ConfigurationError("--shutdown_grace_seconds", absl::StrCat(grace),
                                "--shutdown_grace_seconds in [0, 600]")
                 .message());
    return 2;
  }

  // Signals are taken synchronously by this thread; block them before any other
  // thread exists so every thread inherits the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  absl::StatusOr<std::unique_ptr<ModelRegistry>> registry =
      ModelRegistry::LoadDirectory(options.models_dir);
  if (!registry.ok()) {
    LogError("cannot start: ", registry.status().ToString());
    return 1;
  }
  absl::StatusOr<std::unique_ptr<AnimationServer>> server =
      AnimationServer::Start(options, *std::move(registry));
  if (!server.ok()) {
    LogError("cannot start: ", server.status().ToString());
    return 1;
  }
  LogInfo(
      "stylemotion-server listening on ", options.address, " (port ",
      (*server)->port(), "), ", (*server)->models()->models().size(),
      " models, max ", options.max_sessions, " sessions, ",
      options.generation_threads, " generation threads, lookahead ",
      options.lookahead_frames, " frames, ",
      options.tls.cert_file.empty()
          ? "plaintext"
          : absl::StrCat(
                options.tls.client_ca_file.empty() ? "TLS (" : "mutual TLS (",
                (*server)->tls_certificate(), ")"));
  if ((*server)->metrics_port() > 0) {
    LogInfo(
        "metrics on http://",
        options.metrics_address.substr(0, options.metrics_address.rfind(':')),
        ":", (*server)->metrics_port(), "/metrics");
  }
  // Tests and scripts read this line to find a port picked by the OS.
  std::printf("listening on port %d\n", (*server)->port());
  std::fflush(stdout);

  int signal_number = 0;
  while (sigwait(&signals, &signal_number) == 0 && signal_number == SIGHUP) {
    absl::StatusOr<ModelLoadSummary> reloaded = (*server)->ReloadModels();
    if (reloaded.ok()) {
      LogInfo("SIGHUP: reloaded ", options.models_dir, ": ",
              reloaded->ToString(
                  static_cast<int>((*server)->models()->models().size())));
    } else {
      LogError(
          "SIGHUP: reload failed, still serving the models loaded "
          "before: ",
          reloaded.status().ToString());
    }
    if ((*server)->has_tokens()) {
      absl::StatusOr<int> tokens = (*server)->ReloadTokens();
      if (tokens.ok()) {
        LogInfo("SIGHUP: ", *tokens, " bearer tokens read again");
      } else {
        LogError(
            "SIGHUP: token reload failed, still using the tokens "
            "loaded before: ",
            tokens.status().ToString());
      }
    }
    if ((*server)->tls()) {
      absl::StatusOr<std::string> certificate = (*server)->ReloadTls();
      if (certificate.ok()) {
        LogInfo("SIGHUP: TLS files read again; new connections get ",
                *certificate);
      } else {
        LogError(
            "SIGHUP: TLS reload failed, still serving the certificate "
            "loaded before: ",
            certificate.status().ToString());
      }
    }
  }
  LogInfo("received ", signal_number == SIGTERM ? "SIGTERM" : "SIGINT",
          "; draining");
  (*server)->Drain(absl::Seconds(drain));
  (*server)->Shutdown(absl::Seconds(grace));
  server->reset();
  LogInfo("stopped");
  return 0;
}

}  // namespace
}  // namespace stylemotion::server

int main(int argc, char** argv) {
  stylemotion::SetProgramUsage(
      "Serves StyleMotion models over gRPC (stylemotion.v1.AnimationService).",
      __FILE__);
  stylemotion::ParseCommandLine(argc, argv);
  return stylemotion::server::Run();
}
