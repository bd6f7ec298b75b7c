#include "server/service.h"

#include <algorithm>
#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include "absl/cleanup/cleanup.h"
#include "absl/random/random.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "common/log.h"
#include "server/admission.h"
#include "server/bake.h"
#include "server/conversions.h"
#include "server/crowd.h"
#include "server/monotonic_clock.h"
#include "server/raw_messages.h"
#include "server/requests.h"
#include "server/session_log.h"

namespace stylemotion::server {
namespace {

using ::stylemotion::v1::SessionRequest;
using ::stylemotion::v1::SessionResponse;

constexpr char kDraining[] =
    "server draining (SIGTERM): open the session on another server";

// A Session stream refused before anything is allocated for it (the server's
// --max_streams): it ends at once with `status`.
class RefusedStream final
    : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
 public:
  explicit RefusedStream(const grpc::Status& status) { Finish(status); }
  void OnDone() override { delete this; }
};

// One Session stream. Reactions never block: they convert, post to the
// scheduler or hand a completion to the outbox. Deleted in OnDone only.
// The method is raw (raw_messages.h): a failed read is a half-close, and a
// message that does not parse is INVALID_ARGUMENT.
class SessionReactor final
    : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>,
      public StreamWriter {
 public:
  SessionReactor(grpc::CallbackServerContext* context,
                 const AnimationServiceImpl& service, Scheduler& scheduler,
                 const Outbox::Options& outbox_options,
                 int max_gibbs_iterations, int max_characters,
                 std::atomic<int>* streams_open, std::string tenant)
      : context_(context),
        tenant_(std::move(tenant)),
        service_(service),
        streams_open_(streams_open),
        scheduler_(scheduler),
        max_gibbs_iterations_(max_gibbs_iterations),
        id_(scheduler.NewSessionId()),
        outbox_(std::make_shared<Outbox>(outbox_options, MonotonicNow())),
        characters_(std::make_shared<StreamCharacters>(max_characters)) {
    outbox_->Attach(this);
    scheduler_.AwaitOpen(id_, outbox_);
    StartRead(&request_bytes_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      // The client half-closed (or the call ended). An open session keeps
      // streaming until its limit (proto: half-close keeps receiving frames).
      if (opened_) {
        scheduler_.HalfClose(id_);
      } else if (!outbox_->finish_requested()) {
        Fail(absl::FailedPreconditionError(
            "the client closed its side before sending `open`; the first "
            "SessionRequest must be `open`"));
      }
      return;
    }
    outbox_->NoteClientMessage(MonotonicNow());
    if (close_requested_) {
      // CLOSE promised OK after the queued frames: what follows cannot change
      // the session, so it is read and ignored, valid or not.
      if (!outbox_->finish_requested()) StartRead(&request_bytes_);
      return;
    }
    if (absl::Status status = ParseMessage(request_bytes_, &request_);
        !status.ok()) {
      Fail(status);
      return;
    }
    if (absl::Status status = HandleRequest(); !status.ok()) {
      Fail(status);
      return;
    }
    if (!outbox_->finish_requested()) StartRead(&request_bytes_);
  }

  void OnWriteDone(bool ok) override { outbox_->OnWriteDone(ok); }

  void OnCancel() override {
    outbox_->RequestFinish(absl::CancelledError("the call was cancelled"),
                           /*drain=*/false);
    scheduler_.Cancel(id_, "cancelled (client cancel, deadline or disconnect)");
  }

  void OnDone() override {
    outbox_->Detach();
    scheduler_.Cancel(id_, "stream done");
    streams_open_->fetch_sub(1);
    service_.ReleaseTenantSlot(tenant_);
    delete this;
  }

  // StreamWriter.
  // The outbox keeps one write in flight, so one buffer serves them all.
  void StartWriteMessage(const SessionResponse* message) override {
    if (absl::Status status = SerializeMessage(*message, &response_bytes_);
        !status.ok()) {
      // Only a message over protobuf's 2 GB limit gets here; frames are KBs.
      LogSessionWarning("session ", id_, " ended: ", status.ToString());
      outbox_->RequestFinish(status, /*drain=*/false);
      outbox_->OnWriteDone(false);  // the write never started
      scheduler_.Cancel(id_, status.ToString());
      return;
    }
    StartWrite(&response_bytes_);
  }
  void FinishStream(const absl::Status& status) override {
    if (absl::optional<absl::Cord> retry =
            status.GetPayload(kRetryAfterPayload);
        retry.has_value()) {
      context_->AddTrailingMetadata("grpc-retry-pushback-ms",
                                    std::string(*retry));
    }
    Finish(ToGrpcStatus(status));
  }

 private:
  absl::Status HandleRequest() {
    switch (request_.request_case()) {
      case SessionRequest::kOpen: {
        if (opened_) {
          return absl::FailedPreconditionError(
              "open: the session is already open; `open` may only be the first "
              "SessionRequest");
        }
        if (service_.draining()) return absl::UnavailableError(kDraining);
        // The models hosted now; the session keeps its model to its end,
        // whatever a reload does meanwhile.
        absl::StatusOr<SessionConfig> config = SessionConfigFromProto(
            request_.open(), *service_.models(), max_gibbs_iterations_);
        if (!config.ok()) return config.status();
        config->tenant = tenant_;
        config->peer = service_.PeerName(context_->peer());
        opened_ = true;
        model_ = config->model;
        coordinates_ = config->frame.coordinates;
        pacing_ = config->pacing;
        goal_ability_ = GoalAbility::Of(*config->model,
                                        config->generator.foot_contact_cleanup);
        scheduler_.Open(id_, outbox_, *std::move(config));
        return absl::OkStatus();
      }
      case SessionRequest::kStyle: {
        if (!opened_) {
          return absl::FailedPreconditionError(
              "style: a StyleUpdate came before `open`; the first "
              "SessionRequest "
              "must be `open`");
        }
        // A character that ended a moment ago is not the stream's error:
        // the client is told by event and the stream goes on.
        const std::string& character = request_.style().character_id();
        const std::optional<CharacterEntry> entry =
            characters_->Find(character);
        if (!character.empty() && !entry.has_value()) {
          RefuseCharacterRequest(character,
                                 absl::NotFoundError(absl::StrCat(
                                     "style.character_id '", character,
                                     "' is not a character of this stream")));
          return absl::OkStatus();
        }
        absl::StatusOr<StyleChange> change = StyleChangeFromProto(
            request_.style(), entry.has_value() ? *entry->model : *model_);
        if (!change.ok()) return change.status();
        change->received = MonotonicNow();
        scheduler_.UpdateStyle(SessionOf(character), *std::move(change));
        return absl::OkStatus();
      }
      case SessionRequest::kGoal: {
        if (!opened_) {
          return absl::FailedPreconditionError(
              "goal: a GoalUpdate came before `open`; the first "
              "SessionRequest must be `open`");
        }
        // A bad goal is told to the client as an event; the session goes on.
        const std::string& character = request_.goal().character_id();
        const std::optional<CharacterEntry> entry =
            characters_->Find(character);
        if (!character.empty() && !entry.has_value()) {
          scheduler_.UpdateGoal(
              id_, absl::NotFoundError(
                       absl::StrCat("goal.character_id '", character,
                                    "' is not a character of this stream")));
          return absl::OkStatus();
        }
        scheduler_.UpdateGoal(
            SessionOf(character),
            entry.has_value()
                ? GoalChangeFromProto(request_.goal(), entry->coordinates,
                                      entry->goal_ability)
                : GoalChangeFromProto(request_.goal(), coordinates_,
                                      goal_ability_));
        return absl::OkStatus();
      }
      case SessionRequest::kControl: {
        if (!opened_) {
          return absl::FailedPreconditionError(
              "control: a Control came before `open`; the first SessionRequest "
              "must be `open`");
        }
        absl::StatusOr<ControlAction> action =
            ControlActionFromProto(request_.control());
        if (!action.ok()) return action.status();
        if (*action == ControlAction::kClose) close_requested_ = true;
        scheduler_.Control(id_, *action);
        return absl::OkStatus();
      }
      case SessionRequest::kAddCharacter:
      case SessionRequest::kRemoveCharacter:
        if (!opened_) {
          return absl::FailedPreconditionError(
              "a character came before `open`; the first SessionRequest must "
              "be `open`");
        }
        HandleCharacter();
        return absl::OkStatus();
      case SessionRequest::REQUEST_NOT_SET:
        break;
    }
    return absl::InvalidArgumentError(
        "request: the SessionRequest sets none of open, style, goal, control, "
        "add_character or remove_character");
  }

  // Crowds: a refusal is a KIND_CHARACTER_REJECTED event; the stream goes on.
  void HandleCharacter() {
    absl::Status refused;
    std::string character;
    if (request_.has_add_character()) {
      character = request_.add_character().character_id();
      absl::StatusOr<SessionConfig> config =
          characters_->Add(request_.add_character(), *service_.models(),
                           max_gibbs_iterations_, pacing_);
      if (config.ok()) {
        config->tenant = tenant_;
        config->peer = service_.PeerName(context_->peer());
        scheduler_.AddCharacter(id_, outbox_, *std::move(config));
        return;
      }
      refused = config.status();
    } else {
      character = request_.remove_character().character_id();
      refused = characters_->Remove(character);
      if (refused.ok()) {
        scheduler_.Cancel(SessionOf(character), "removed by the client");
        return;
      }
    }
    RefuseCharacterRequest(character, refused);
  }

  // A KIND_CHARACTER_REJECTED event for a request about `character`.
  void RefuseCharacterRequest(const std::string& character,
                              const absl::Status& refused) {
    SessionNotice notice;
    notice.kind = SessionNotice::Kind::kCharacterRejected;
    notice.message = absl::StrCat(absl::StatusCodeToString(refused.code()),
                                  ": ", refused.message());
    SessionResponse response;
    FillEvent(notice, response.mutable_event());
    response.mutable_event()->set_character_id(character);
    outbox_->PushEvent(std::move(response));
  }

  // The scheduler's id of the stream's own session ("") or a character's.
  std::string SessionOf(const std::string& character) const {
    return character.empty() ? id_
                             : StreamCharacters::SessionId(id_, character);
  }

  // Ends the stream with `status` and frees whatever the scheduler holds.
  void Fail(const absl::Status& status) {
    const std::string message = BoundedMessage(status.ToString());
    LogSessionWarning("session ", id_, " request rejected: ", message);
    outbox_->RequestFinish(status, /*drain=*/false);
    scheduler_.Cancel(id_, absl::StrCat("client error ", message));
  }

  grpc::CallbackServerContext* const context_;
  const std::string tenant_;  // who opened the stream ("": no tokens)
  const AnimationServiceImpl& service_;
  std::atomic<int>* const streams_open_;  // the service's count of streams
  Scheduler& scheduler_;
  const int max_gibbs_iterations_;
  const std::string id_;
  const std::shared_ptr<Outbox> outbox_;
  // Reaction state: reads are serialised, so only OnReadDone touches these.
  grpc::ByteBuffer request_bytes_;
  SessionRequest request_;
  bool opened_ = false;
  bool close_requested_ = false;
  std::shared_ptr<const StyleModel> model_;
  // What goals are read against (GoalChangeFromProto).
  CoordinateSystem coordinates_ = CoordinateSystem::kNative;
  GoalAbility goal_ability_;
  Pacing pacing_ = Pacing::kRealTime;  // the stream's, which characters take
  // Shared, weakly, with the characters' end callbacks the scheduler calls.
  std::shared_ptr<StreamCharacters> characters_;
  // The write in flight; written by whichever thread starts a write, one at a
  // time (the outbox's lock orders them).
  grpc::ByteBuffer response_bytes_;
};

// Every session's outbox counts into one StreamLatencies, the caller's or a new
// one.
ServiceOptions WithStreamLatencies(ServiceOptions options) {
  if (options.outbox.latencies == nullptr)
    options.outbox.latencies = std::make_shared<StreamLatencies>();
  return options;
}

}  // namespace

SchedulerOptions AnimationServiceImpl::WithModelHosted(
    SchedulerOptions options, const AnimationServiceImpl* service) {
  options.model_hosted = [service](const StyleModel* model) {
    return service->models()->Hosts(model);
  };
  return options;
}

std::shared_ptr<const ModelRegistry> AnimationServiceImpl::models() const {
  absl::MutexLock lock(&registry_mu_);
  return registry_;
}

void AnimationServiceImpl::ReplaceModels(
    std::shared_ptr<const ModelRegistry> registry) {
  {
    absl::MutexLock lock(&registry_mu_);
    registry_.swap(registry);
  }
  // The old registry (in `registry`) goes when its last reader is done; the
  // scheduler frees the steppers of models it no longer hosts.
  scheduler_.ModelsChanged();
}

AnimationServiceImpl::AnimationServiceImpl(
    std::shared_ptr<const ModelRegistry> registry,
    const ServiceOptions& options)
    : registry_(std::move(registry)),
      options_(WithStreamLatencies(options)),
      scheduler_(WithModelHosted(options.scheduler, this)),
      bake_pool_(options.bake_workers, options.bake_queue),
      tenant_streams_(options.max_sessions_per_tenant),
      tenant_bakes_(options.max_bakes_per_tenant) {
  scheduler_.Start();
}

AnimationServiceImpl::~AnimationServiceImpl() { Shutdown(); }

void AnimationServiceImpl::Shutdown() {
  scheduler_.Stop();
  bake_pool_.Stop();
}

grpc::ServerUnaryReactor* AnimationServiceImpl::ListModels(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request_bytes,
    grpc::ByteBuffer* response_bytes) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (absl::StatusOr<std::string> tenant = Authenticate(*context);
      !tenant.ok()) {
    reactor->Finish(ToGrpcStatus(tenant.status()));
    return reactor;
  }
  v1::ListModelsRequest request;
  v1::ListModelsResponse response;
  absl::Status status = ParseMessage(*request_bytes, &request);
  if (status.ok()) {
    // Held for the loop: a reload may drop the service's reference meanwhile
    // (a range-for would keep only the vector, not the registry).
    const std::shared_ptr<const ModelRegistry> registry = models();
    for (const HostedModel& hosted : registry->models()) {
      FillModelInfo(hosted, /*include_skeleton=*/false, response.add_models());
    }
  }
  FinishUnary(reactor, status, response, response_bytes);
  return reactor;
}

grpc::ServerUnaryReactor* AnimationServiceImpl::DescribeModel(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request_bytes,
    grpc::ByteBuffer* response_bytes) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (absl::StatusOr<std::string> tenant = Authenticate(*context);
      !tenant.ok()) {
    reactor->Finish(ToGrpcStatus(tenant.status()));
    return reactor;
  }
  v1::DescribeModelRequest request;
  v1::ModelInfo response;
  absl::Status status = ParseMessage(*request_bytes, &request);
  if (status.ok()) {
    const std::shared_ptr<const ModelRegistry> registry = models();
    absl::StatusOr<const HostedModel*> hosted =
        registry->Lookup(request.model_id(), "model_id");
    status = hosted.status();
    if (hosted.ok()) {
      FillModelInfo(**hosted, /*include_skeleton=*/true, &response);
    }
  }
  FinishUnary(reactor, status, response, response_bytes);
  return reactor;
}

grpc::Status AnimationServiceImpl::AdmitBake(
    grpc::CallbackServerContext* context) {
  const SchedulerStats stats = scheduler_.stats();
  const int threads = options_.scheduler.generation_threads;
  const int cores =
      std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const int admitted = bakes_admitted_.fetch_add(1);
  if (AdmitsBake(stats.tick_fraction, threads, cores, admitted,
                 options_.scheduler.admission_target)) {
    return grpc::Status::OK;
  }
  bakes_admitted_.fetch_sub(1);
  ++bakes_refused_headroom_;
  context->AddTrailingMetadata("grpc-retry-pushback-ms", kRetryAfterMs);
  return grpc::Status(
      grpc::StatusCode::RESOURCE_EXHAUSTED,
      absl::StrFormat(
          "no headroom for a bake: it takes one of the %d cores, and the "
          "real-time sessions' steps take %.0f%% of the tick on %d "
          "generation threads, with %d bakes already admitted "
          "(--admission_target %.0f%%); retry in a few seconds or on another "
          "server",
          cores, 100 * stats.tick_fraction, threads, admitted,
          100 * options_.scheduler.admission_target));
}

grpc::ServerUnaryReactor* AnimationServiceImpl::Bake(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request_bytes,
    grpc::ByteBuffer* response_bytes) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  absl::StatusOr<std::string> tenant = Authenticate(*context);
  if (!tenant.ok()) {
    reactor->Finish(ToGrpcStatus(tenant.status()));
    return reactor;
  }
  if (draining_) {
    ++bakes_failed_;
    reactor->Finish(grpc::Status(grpc::StatusCode::UNAVAILABLE,
                                 "server draining (SIGTERM): bake on another "
                                 "server"));
    return reactor;
  }
  v1::BakeRequest request;
  if (absl::Status status = ParseMessage(*request_bytes, &request);
      !status.ok()) {
    ++bakes_failed_;
    reactor->Finish(ToGrpcStatus(status));
    return reactor;
  }
  const int64_t max_frames =
      static_cast<int64_t>(options_.scheduler.max_frames_per_session);
  absl::StatusOr<BakeSpec> spec =
      BakeSpecFromProto(request, *models(), max_frames);
  if (!spec.ok()) {
    ++bakes_failed_;
    reactor->Finish(ToGrpcStatus(spec.status()));
    return reactor;
  }
  if (!tenant_bakes_.Take(*tenant)) {
    ++bakes_failed_;
    reactor->Finish(grpc::Status(
        grpc::StatusCode::RESOURCE_EXHAUSTED,
        absl::StrCat("tenant '", *tenant, "' has ",
                     options_.max_bakes_per_tenant,
                     " bakes running or waiting (--max_bakes_per_tenant)")));
    return reactor;
  }
  if (grpc::Status admitted = AdmitBake(context); !admitted.ok()) {
    tenant_bakes_.Release(*tenant);
    ++bakes_failed_;
    reactor->Finish(admitted);
    return reactor;
  }
  if (!spec->rng_seed_given) {
    absl::BitGen gen;
    spec->generator.rng_seed = absl::Uniform<uint64_t>(gen);
  }
  auto shared_spec = std::make_shared<BakeSpec>(*std::move(spec));
  const absl::Duration max_bake = options_.max_bake;
  const int64_t max_bytes = options_.max_message_bytes;
  WorkerPool* pool = &bake_pool_;
  std::atomic<int64_t>* bakes_ok = &bakes_ok_;
  std::atomic<int64_t>* bakes_failed = &bakes_failed_;
  std::atomic<int>* bakes_admitted = &bakes_admitted_;
  TenantQuota* tenant_bakes = &tenant_bakes_;
  auto job = [context, bakes_ok, bakes_failed, bakes_admitted, tenant_bakes,
              tenant = *tenant, response_bytes, reactor, shared_spec, max_bake,
              max_bytes, pool](bool stopping) {
    absl::Cleanup release = [bakes_admitted, tenant_bakes, &tenant] {
      bakes_admitted->fetch_sub(1);
      tenant_bakes->Release(tenant);
    };
    if (stopping) {
      ++*bakes_failed;
      reactor->Finish(
          grpc::Status(grpc::StatusCode::UNAVAILABLE, "server shutting down"));
      return;
    }
    const BakeSpec& s = *shared_spec;
    const absl::Time start = MonotonicNow();
    auto response = std::make_unique<v1::BakeResponse>();
    auto stop = [context, pool]() -> absl::Status {
      if (pool->stopping())
        return absl::UnavailableError("server shutting down");
      if (context->IsCancelled()) return absl::CancelledError("bake cancelled");
      return absl::OkStatus();
    };
    const absl::Status status =
        BakeToResponse(s, start + max_bake, max_bytes, stop, response.get());
    ++*(status.ok() ? bakes_ok : bakes_failed);
    LogInfo("bake ended: model=", s.model_id,
            " mode=", InterpolationModeToString(s.generator.mode),
            " frames=", response->frames_size(),
            " duration=", absl::FormatDuration(MonotonicNow() - start),
            " status=", BoundedMessage(status.ToString()));
    FinishUnary(reactor, status, *response, response_bytes);
  };
  if (!bake_pool_.TrySubmit(std::move(job))) {
    bakes_admitted_.fetch_sub(1);
    tenant_bakes_.Release(*tenant);
    ++bakes_failed_;
    reactor->Finish(grpc::Status(
        bake_pool_.stopping() ? grpc::StatusCode::UNAVAILABLE
                              : grpc::StatusCode::RESOURCE_EXHAUSTED,
        bake_pool_.stopping()
            ? "server shutting down"
            : absl::StrCat("every bake worker (", options_.bake_workers,
                           ", --worker_threads) is busy and ",
                           options_.bake_queue,
                           " bakes are waiting; retry later")));
  }
  return reactor;
}

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>*
AnimationServiceImpl::Session(grpc::CallbackServerContext* context) {
  absl::StatusOr<std::string> tenant = Authenticate(*context);
  if (!tenant.ok()) return new RefusedStream(ToGrpcStatus(tenant.status()));
  if (draining_) {
    return new RefusedStream(
        grpc::Status(grpc::StatusCode::UNAVAILABLE, std::string(kDraining)));
  }
  if (streams_open_.fetch_add(1) >= options_.max_streams) {
    streams_open_.fetch_sub(1);
    ++streams_refused_;
    return new RefusedStream(grpc::Status(
        grpc::StatusCode::RESOURCE_EXHAUSTED,
        absl::StrCat("the server has ", options_.max_streams,
                     " Session streams open (--max_streams); retry later")));
  }
  if (!TakeTenantSlot(*tenant)) {
    streams_open_.fetch_sub(1);
    ++streams_refused_;
    return new RefusedStream(grpc::Status(
        grpc::StatusCode::RESOURCE_EXHAUSTED,
        absl::StrCat("tenant '", *tenant, "' has ",
                     options_.max_sessions_per_tenant,
                     " Session streams open (--max_sessions_per_tenant)")));
  }
  return new SessionReactor(context, *this, scheduler_, options_.outbox,
                            options_.max_session_gibbs_iterations,
                            options_.max_characters_per_stream, &streams_open_,
                            *std::move(tenant));
}

absl::StatusOr<std::string> AnimationServiceImpl::Authenticate(
    const grpc::CallbackServerContext& context) const {
  if (options_.tokens == nullptr) return std::string();
  const auto& metadata = context.client_metadata();
  auto it = metadata.find("authorization");
  std::optional<absl::string_view> authorization;
  if (it != metadata.end()) {
    authorization = absl::string_view(it->second.data(), it->second.size());
  }
  return options_.tokens->Authenticate(authorization);
}

bool AnimationServiceImpl::TakeTenantSlot(const std::string& tenant) const {
  return tenant_streams_.Take(tenant);
}

void AnimationServiceImpl::ReleaseTenantSlot(const std::string& tenant) const {
  tenant_streams_.Release(tenant);
}

}  // namespace stylemotion::server
