#include "client/load_driver.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "client/client.h"
#include "client/load_session_run.h"
#include "client/process_stats.h"
#include "client/style_schedule.h"
#include "client/types.h"
#include "common/config_error.h"
#include "common/status_macros.h"
#include "grpcpp/create_channel.h"
#include "grpcpp/security/credentials.h"
#include "grpcpp/support/channel_arguments.h"

namespace stylemotion::client::loadtest {
namespace {

using internal::RandomStyle;
using internal::SessionRun;
using internal::Uniform;

std::shared_ptr<grpc::Channel> MakeChannel(const Options& options, int index) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  // A channel of its own (its own TCP connection), not a shared subchannel.
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  args.SetInt("stylemotion.loadtest.channel", index);
  if (!options.tls_server_name.empty())
    args.SetSslTargetNameOverride(options.tls_server_name);
  return grpc::CreateCustomChannel(options.server,
                                   options.credentials != nullptr
                                       ? options.credentials
                                       : grpc::InsecureChannelCredentials(),
                                   args);
}

}  // namespace

Summary Summarize(std::vector<double> samples) {
  Summary s;
  if (samples.empty()) return s;
  std::sort(samples.begin(), samples.end());
  s.count = static_cast<int64_t>(samples.size());
  double sum = 0;
  for (const double v : samples) sum += v;
  s.mean = sum / static_cast<double>(samples.size());
  s.p50 = Percentile(samples, 50);
  s.p95 = Percentile(samples, 95);
  s.p99 = Percentile(samples, 99);
  s.max = samples.back();
  return s;
}

int64_t Report::error_count() const {
  int64_t n = 0;
  for (const auto& [code, count] : errors) n += count;
  return n;
}

bool MeetsLatencyTarget(const Report& report, std::string* reason) {
  std::string why;
  const double period = report.fps > 0 ? 1.0 / report.fps : 0;
  if (report.error_count() > 0) {
    std::vector<std::string> parts;
    for (const auto& [code, count] : report.errors) {
      parts.push_back(absl::StrCat(code, " x", count));
    }
    why = absl::StrCat("errors: ", absl::StrJoin(parts, ", "));
  } else if (report.frames_delivered == 0) {
    why = "no frames delivered";
  } else if (report.sessions_started <
             report.sessions_opened - report.client_disconnects) {
    // A session that never started expected no frames: without this, a
    // server (or an HTTP/2 stream limit) that holds sessions back passes.
    why = absl::StrFormat(
        "%d of %d sessions never received a frame (held back by the server "
        "or a concurrent-stream limit: --max_streams_per_connection)",
        report.sessions_opened - report.client_disconnects -
            report.sessions_started,
        report.sessions_opened - report.client_disconnects);
  } else if (report.frames_expected > 0 &&
             report.frames_delivered < 0.95 * report.frames_expected) {
    // Lateness is measured on the frames that came: a server that stalls
    // delivers few frames, none of them late.
    why = absl::StrFormat(
        "only %d of %d expected frames arrived (%.1f%%; at least 95%% needed)",
        report.frames_delivered, report.frames_expected,
        100.0 * report.frames_delivered / report.frames_expected);
  } else if (!(report.client_lateness.p99 < period)) {
    why = absl::StrFormat(
        "p99 client lateness %.1f ms >= one frame period "
        "%.1f ms",
        report.client_lateness.p99 * 1e3, period * 1e3);
  }
  if (reason != nullptr) *reason = why;
  return why.empty();
}

namespace {

// Channels to the server, each connected within connect_timeout.
absl::Status Connect(const Options& options,
                     std::vector<std::unique_ptr<StyleMotionClient>>* out) {
  std::vector<std::unique_ptr<StyleMotionClient>>& clients = *out;
  for (int c = 0; c < options.channels; ++c) {
    ClientOptions client_options;
    client_options.rpc_timeout = options.connect_timeout;
    client_options.bearer_token = options.bearer_token;
    clients.push_back(std::make_unique<StyleMotionClient>(
        MakeChannel(options, c), client_options));
  }
  for (int c = 0; c < options.channels; ++c) {
    if (!clients[c]->WaitForConnected(options.connect_timeout)) {
      // A call on the failed channel fails at once with gRPC's reason (no
      // server, a TLS handshake refused, a name not in the certificate).
      const absl::Status why = clients[c]->ListModels().status();
      return absl::UnavailableError(absl::StrCat(
          "cannot connect to ", options.server, " (channel ", c, ") within ",
          absl::FormatDuration(options.connect_timeout),
          "; is stylemotion-server running there? gRPC says: ", why.message()));
    }
  }
  return absl::OkStatus();
}

// The model, checked against the options.
absl::StatusOr<v1::ModelInfo> DescribeAndCheck(StyleMotionClient& client,
                                               const Options& options) {
  absl::StatusOr<v1::ModelInfo> model = client.DescribeModel(options.model_id);
  if (!model.ok()) {
    return absl::Status(
        model.status().code(),
        absl::StrCat("DescribeModel(\"", options.model_id,
                     "\"): ", std::string(model.status().message())));
  }
  if (std::find(model->modes().begin(), model->modes().end(), options.mode) ==
      model->modes().end()) {
    std::vector<std::string> supported;
    for (int mode : model->modes()) {
      supported.push_back(
          InterpolationModeToString(static_cast<v1::InterpolationMode>(mode)));
    }
    return ConfigurationError(
        "Options::mode", InterpolationModeToString(options.mode),
        absl::StrCat("a mode of model ", options.model_id, ": ",
                     absl::StrJoin(supported, " or ")));
  }
  if (model->styles().empty()) {
    return absl::FailedPreconditionError(
        absl::StrCat("model ", options.model_id, " lists no styles"));
  }
  if (model->styles_size() < options.styles_per_session) {
    return ConfigurationError(
        "Options::styles_per_session", absl::StrCat(options.styles_per_session),
        absl::StrCat("<= the ", model->styles_size(), " style(s) of model ",
                     options.model_id));
  }
  if (!(model->fps() > 0)) {
    return absl::FailedPreconditionError(absl::StrCat(
        "model ", options.model_id, " reports fps ", model->fps()));
  }

  return model;
}

Report StartReport(const Options& options, const v1::ModelInfo& model) {
  Report report;
  report.server = options.server;
  report.model_id = options.model_id;
  report.model_kind = ModelKindToString(model.kind());
  report.mode = InterpolationModeToString(options.mode);
  report.fps = model.fps();
  report.gibbs_iterations = options.gibbs_iterations;
  report.default_gibbs_iterations = model.default_gibbs_iterations();
  report.sessions = options.sessions;
  report.channels = options.channels;
  report.characters_per_stream = options.characters_per_stream;
  report.streams = (options.sessions + options.characters_per_stream - 1) /
                   options.characters_per_stream;
  report.styles_per_session = options.styles_per_session;
  report.duration_seconds = absl::ToDoubleSeconds(options.duration);
  report.ramp_seconds = absl::ToDoubleSeconds(options.ramp);
  report.disconnect_fraction = options.disconnect_fraction;
  report.paused = options.pause_sessions;
  report.seed = options.seed;

  return report;
}

// The server process before anything opens (with Options::server_pid).
absl::Status StartServerStats(const Options& options, ServerStats* server,
                              std::optional<ProcSample>* cpu_start) {
  if (options.server_pid <= 0) return absl::OkStatus();
  *cpu_start = ReadProcStat(options.server_pid);
  if (!cpu_start->has_value()) {
    return absl::NotFoundError(absl::StrCat(
        "Options::server_pid = ", options.server_pid, ": cannot read /proc/",
        options.server_pid, "/stat (no such process on this machine?)"));
  }
  server->pid = options.server_pid;
  server->cores = static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
  server->rss_start_kib = ReadRssKib(options.server_pid);
  server->rss_peak_kib = server->rss_start_kib;
  return absl::OkStatus();
}

// The server's CPU and memory over the window, at its end.
void EndServerStats(const std::optional<ProcSample>& cpu_start,
                    ServerStats* server) {
  if (server->pid <= 0) return;
  std::optional<ProcSample> cpu_end = ReadProcStat(server->pid);
  server->rss_end_kib = ReadRssKib(server->pid);
  server->rss_peak_kib = std::max(server->rss_peak_kib, server->rss_end_kib);
  if (cpu_end.has_value()) {
    server->measured = true;
    server->cpu_seconds = cpu_end->cpu_seconds - cpu_start->cpu_seconds;
    server->window_seconds =
        absl::ToDoubleSeconds(cpu_end->when - cpu_start->when);
    if (server->window_seconds > 0) {
      server->cpu_percent_of_one_core =
          100.0 * server->cpu_seconds / server->window_seconds;
      server->cpu_percent_of_all_cores =
          server->cpu_percent_of_one_core / std::max(1, server->cores);
    }
  }
}

// Closes what is still running, then cancels what does not end in time. A
// crowd character ends with its stream, unless it ended before.
void EndSessions(const Options& options,
                 std::vector<std::unique_ptr<SessionRun>>& runs) {
  for (auto& run : runs) {
    if (run->session && !run->ended) run->session->Close().IgnoreError();
  }
  const absl::Time grace_end = absl::Now() + options.end_grace;
  for (auto& run : runs) {
    if (!run->session) continue;
    const absl::Duration left =
        std::max(absl::ZeroDuration(), grace_end - absl::Now());
    if (!run->session->AwaitFor(left).has_value()) {
      run->cancelled_at_end = true;
      run->session->Cancel();
    }
  }
  for (auto& run : runs) {
    if (run->session) run->final_status = run->session->Await();
  }
  for (auto& run : runs) {
    if (!run->is_character() || !run->opened) continue;
    run->cancelled_at_end = run->stream->cancelled_at_end;
    if (run->cancelled_on_purpose) {
      run->final_status = absl::CancelledError("removed by the load tester");
    } else {
      run->final_status =
          run->CharacterEnd().value_or(run->stream->final_status);
    }
  }
}

// Counts every session's outcome and frames into the report.
void Tally(const Options& options,
           std::vector<std::unique_ptr<SessionRun>>& runs, double fps,
           absl::Time end, Report* report_out) {
  Report& report = *report_out;
  std::vector<double> client_lateness;
  std::vector<double> server_lateness;
  std::vector<double> first_frame;
  std::vector<double> style_latency;
  for (auto& run_ptr : runs) {
    SessionRun& run = *run_ptr;
    if (!run.opened) continue;
    absl::Status status =
        run.open_error.has_value() ? *run.open_error : run.final_status;
    if (status.ok()) {
      ++report.sessions_closed_ok;
    } else if (status.code() == absl::StatusCode::kCancelled &&
               run.cancelled_on_purpose) {
      ++report.client_disconnects;
    } else if (status.code() == absl::StatusCode::kCancelled &&
               run.cancelled_at_end) {
      ++report.sessions_cancelled_at_end;
    } else {
      const std::string code = absl::StatusCodeToString(status.code());
      ++report.errors[code];
      report.error_examples.emplace(code, std::string(status.message()));
    }
    absl::MutexLock lock(&run.mu);
    report.frames_delivered += run.frames;
    report.frames_missing += run.missing;
    report.frames_held_back += run.held_back;
    report.backpressure_events += run.backpressure_events;
    report.style_updates_acknowledged += run.style_acks;
    if (run.got_first) {
      ++report.sessions_started;
      first_frame.push_back(
          absl::ToDoubleSeconds(run.first_arrival - run.open_time));
      if (!options.pause_sessions) {
        const double covered =
            absl::ToDoubleSeconds(std::min(run.stream_end, end) -
                                  run.first_arrival) -
            run.origin;
        if (covered > 0) {
          report.frames_expected +=
              static_cast<int64_t>(std::floor(covered * fps)) + 1;
        }
      }
    }
    for (const double offset : run.offsets) {
      client_lateness.push_back(offset - run.origin);
    }
    server_lateness.insert(server_lateness.end(), run.server_lateness.begin(),
                           run.server_lateness.end());
    style_latency.insert(style_latency.end(), run.style_latency.begin(),
                         run.style_latency.end());
  }
  report.client_lateness = Summarize(std::move(client_lateness));
  report.server_lateness = Summarize(std::move(server_lateness));
  report.time_to_first_frame = Summarize(std::move(first_frame));
  report.style_update_latency = Summarize(std::move(style_latency));
}

// What the driver loop works with.
struct Drive {
  const Options& options;
  std::vector<std::unique_ptr<StyleMotionClient>>& clients;
  const std::vector<std::string>& styles;
  const std::vector<StyleWeights>& initial_styles;
  double fps = 0;
  bool style_updates = false;
  std::mt19937_64& rng;
  Report* report;

  absl::Duration NextStyleInterval() {
    return Uniform(rng, options.style_interval * 0.5,
                   options.style_interval * 1.5);
  }
};

// Opens a stream's own session (a call) or adds a character to its stream.
void OpenRun(SessionRun& run, absl::Time now, Drive& d) {
  LiveSession::Options session_options;
  session_options.model_id = d.options.model_id;
  session_options.style = d.initial_styles[run.index];
  session_options.mode = d.options.mode;
  session_options.pacing = v1::PACING_REAL_TIME;
  session_options.rng_seed = d.rng();
  session_options.gibbs_iterations = d.options.gibbs_iterations;
  {
    absl::MutexLock lock(&run.mu);
    run.open_time = absl::Now();
  }
  run.opened = true;
  ++d.report->sessions_opened;
  if (d.style_updates) run.next_style = now + d.NextStyleInterval();
  if (run.is_character()) {
    const SessionRun& stream = *run.stream;
    const absl::Status added =
        stream.session == nullptr || stream.ended
            ? absl::FailedPreconditionError(absl::StrCat(
                  "character ", run.character_id, ": its stream (session ",
                  stream.index, ") is not open"))
            : stream.session->AddCharacter(run.character_id, session_options);
    if (!added.ok()) {
      run.open_error = added;
      run.ended = true;
    }
    return;
  }
  // The call's frames and events go to the run (or character) they name.
  SessionRun* r = &run;
  session_options.on_frame = [r, fps = d.fps](const v1::Frame& frame) {
    r->Route(frame.character_id())->OnFrame(frame, fps);
  };
  session_options.on_event = [r](const v1::SessionEvent& event) {
    r->Route(event.character_id())->OnEvent(event);
  };
  absl::StatusOr<std::unique_ptr<LiveSession>> session =
      d.clients[run.channel]->OpenSession(std::move(session_options));
  if (!session.ok()) {
    run.open_error = session.status();
    run.ended = true;
    return;
  }
  run.session = *std::move(session);
}

// Whether the run's call, or the character on it, has ended on its own (an
// error, the frame limit, a rejected character).
bool EndedOnItsOwn(const SessionRun& run) {
  const SessionRun& stream = *run.stream;
  if (run.is_character() && run.CharacterEnd().has_value()) return true;
  return stream.ended ||
         (stream.session != nullptr &&
          stream.session->AwaitFor(absl::ZeroDuration()).has_value());
}

// A random style update of the run (on its stream, by character id).
void SendStyleUpdate(SessionRun& run, Drive& d) {
  LiveSession& call = *run.stream->session;
  const StyleWeights weights =
      RandomStyle(d.styles, d.options.styles_per_session, d.rng);
  const absl::Duration transition =
      Uniform(d.rng, absl::ZeroDuration(), d.options.max_transition);
  // Noted before sending: the acknowledgement may come back on a gRPC
  // thread before SetStyle returns.
  run.NoteStyleSent(absl::Now());
  const absl::Status sent =
      call.SetStyle(weights, transition, /*at_frame=*/0, run.character_id);
  if (sent.ok()) {
    ++d.report->style_updates_sent;
  } else {
    run.NoteStyleNotSent();
    if (!call.AwaitFor(absl::ZeroDuration()).has_value())
      ++d.report->style_update_failures;
  }
}

// One run's turn in the driver loop: open it when planned, then pause,
// disconnect or send style updates as the options ask. Lowers *wake to when
// it next needs a turn.
void StepSession(SessionRun& run, absl::Time now, absl::Time* wake, Drive& d) {
  if (!run.opened) {
    if (now < run.planned_open) {
      *wake = std::min(*wake, run.planned_open);
      return;
    }
    OpenRun(run, now, d);
  }
  if (run.ended) return;
  if (EndedOnItsOwn(run)) {
    run.ended = true;
    return;
  }
  if (d.options.pause_sessions) {
    if (!run.paused) {
      bool got_first = false;
      {
        absl::MutexLock lock(&run.mu);
        got_first = run.got_first;
      }
      if (got_first) {
        run.paused = run.session->Pause().ok();
      } else {
        *wake = std::min(*wake, now + absl::Milliseconds(10));
      }
    }
    return;
  }
  if (run.disconnect_at.has_value()) {
    if (now >= *run.disconnect_at) {
      run.cancelled_on_purpose = true;
      if (run.is_character()) {
        run.stream->session->RemoveCharacter(run.character_id).IgnoreError();
      } else {
        run.session->Cancel();
      }
      run.ended = true;
      return;
    }
    *wake = std::min(*wake, *run.disconnect_at);
  }
  if (now >= run.next_style) {
    SendStyleUpdate(run, d);
    run.next_style = now + d.NextStyleInterval();
  }
  *wake = std::min(*wake, run.next_style);
}

// The plan of a run: one SessionRun per session (or character) with its
// stream, channel and open time, its opening style, and the disconnects.
std::vector<std::unique_ptr<SessionRun>> PlanRuns(
    const Options& options, const std::vector<std::string>& styles,
    absl::Time start, std::mt19937_64& rng,
    std::vector<StyleWeights>* initial_styles) {
  const absl::Time window_end = start + options.duration;
  const int n = options.sessions;
  const int per_stream = options.characters_per_stream;
  std::vector<std::unique_ptr<SessionRun>> runs;
  for (int i = 0; i < n; ++i) {
    auto run = std::make_unique<SessionRun>();
    run->index = i;
    run->channel = (i / per_stream) % options.channels;
    run->planned_open = start + options.ramp * i / n;
    run->stream_end = window_end;
    if (i % per_stream != 0) {
      run->stream = runs[i - i % per_stream].get();
      run->character_id = absl::StrCat("c", i);
      run->stream->characters[run->character_id] = run.get();
    }
    runs.push_back(std::move(run));
    initial_styles->push_back(
        RandomStyle(styles, options.styles_per_session, rng));
  }
  if (options.pause_sessions || options.disconnect_fraction <= 0) return runs;
  // Who may disconnect: every session, or in crowd mode the added characters.
  std::vector<int> order;
  for (int i = 0; i < n; ++i) {
    if (per_stream == 1 || runs[i]->is_character()) order.push_back(i);
  }
  const int disconnects = static_cast<int>(std::lround(
      options.disconnect_fraction * static_cast<double>(order.size())));
  std::shuffle(order.begin(), order.end(), rng);
  std::uniform_real_distribution<double> when(0.1, 0.9);
  for (int k = 0; k < disconnects; ++k) {
    SessionRun& run = *runs[order[k]];
    run.disconnect_at =
        run.planned_open + (window_end - run.planned_open) * when(rng);
    run.stream_end = *run.disconnect_at;
  }
  return runs;
}

}  // namespace

absl::StatusOr<Report> Run(const Options& options) {
  RETURN_IF_ERROR(Validate(options));
  std::vector<std::unique_ptr<StyleMotionClient>> clients;
  RETURN_IF_ERROR(Connect(options, &clients));
  absl::StatusOr<v1::ModelInfo> model = DescribeAndCheck(*clients[0], options);
  if (!model.ok()) return model.status();
  const std::vector<std::string> styles(model->styles().begin(),
                                        model->styles().end());
  const double fps = model->fps();
  Report report = StartReport(options, *model);
  ServerStats& server = report.server_stats;
  std::optional<ProcSample> cpu_start;
  RETURN_IF_ERROR(StartServerStats(options, &server, &cpu_start));

  // The plan: open times, style vectors, disconnects.
  std::mt19937_64 rng(options.seed);
  const absl::Time start = absl::Now();
  const absl::Time window_end = start + options.duration;
  std::vector<StyleWeights> initial_styles;
  std::vector<std::unique_ptr<SessionRun>> runs =
      PlanRuns(options, styles, start, rng, &initial_styles);
  const bool style_updates =
      !options.pause_sessions && options.style_interval > absl::ZeroDuration();
  Drive drive{options, clients,       styles, initial_styles,
              fps,     style_updates, rng,    &report};

  const double client_cpu_start = ProcessCpuSeconds();
  report.load_average_start = LoadAverage();
  absl::Time next_rss_sample = start + absl::Seconds(1);
  // The driver loop: opens, style updates, disconnects, pauses, RSS samples.
  while (true) {
    const absl::Time now = absl::Now();
    if (now >= window_end) break;
    absl::Time wake = window_end;
    for (auto& run : runs) StepSession(*run, now, &wake, drive);
    if (server.pid > 0 && now >= next_rss_sample) {
      server.rss_peak_kib =
          std::max(server.rss_peak_kib, ReadRssKib(server.pid));
      next_rss_sample = now + absl::Seconds(1);
    }
    if (server.pid > 0) wake = std::min(wake, next_rss_sample);
    const absl::Duration sleep = wake - absl::Now();
    if (sleep > absl::ZeroDuration()) absl::SleepFor(sleep);
  }

  // The end of the measured window.
  const absl::Time end = absl::Now();
  EndServerStats(cpu_start, &server);
  const double client_cpu = ProcessCpuSeconds() - client_cpu_start;
  report.load_average_end = LoadAverage();
  report.client_cpu_percent_of_one_core =
      100.0 * client_cpu / std::max(1e-9, absl::ToDoubleSeconds(end - start));

  EndSessions(options, runs);
  report.wall_seconds = absl::ToDoubleSeconds(absl::Now() - start);
  Tally(options, runs, fps, end, &report);
  runs.clear();  // every call has ended; destroys the sessions first
  return report;
}

}  // namespace stylemotion::client::loadtest
