#include "client/client.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <string>
#include <utility>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "absl/synchronization/notification.h"
#include "absl/time/clock.h"
#include "common/config_error.h"
#include "common/status_macros.h"
#include "grpcpp/client_context.h"
#include "grpcpp/create_channel.h"
#include "grpcpp/security/credentials.h"
#include "grpcpp/support/channel_arguments.h"
#include "grpcpp/support/client_callback.h"

namespace stylemotion::client {
namespace {

// Events kept for TakeEvents(); older ones are dropped.
constexpr size_t kMaxKeptEvents = 1024;
// Style updates and controls waiting behind the write in flight.
constexpr size_t kMaxPendingWrites = 256;

std::chrono::system_clock::time_point DeadlineAfter(absl::Duration timeout) {
  return absl::ToChronoTime(absl::Now() + timeout);
}

void AddStyleWeights(const StyleWeights& weights,
                     google::protobuf::RepeatedPtrField<v1::StyleWeight>* out) {
  for (const auto& [name, weight] : weights) {
    v1::StyleWeight* w = out->Add();
    w->set_style(name);
    w->set_weight(weight);
  }
}

// Both sessions' and bakes' gibbs_iterations; `options` names the struct.
absl::Status ValidateGibbsIterations(absl::string_view options,
                                     int gibbs_iterations) {
  if (gibbs_iterations >= 0) return absl::OkStatus();
  return ConfigurationError(absl::StrCat(options, "::gibbs_iterations"),
                            absl::StrCat(gibbs_iterations),
                            ">= 0 (0: the model's default)");
}

// A value as an error shows it: "" when empty.
std::string ValueOrEmptyQuotes(const std::string& text) {
  return text.empty() ? "\"\"" : text;
}

}  // namespace

absl::Status FromGrpcStatus(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()),
                      status.error_message());
}

std::string StatusToString(const absl::Status& status) {
  if (status.ok()) return "OK";
  return absl::StrCat(absl::StatusCodeToString(status.code()), ": ",
                      status.message());
}

namespace internal {

// The reactor of one Session call. Threading:
//  * One hold keeps OnDone away while the library may still start a read (a
//  parked
//    pull-mode read restarted by NextFrame or Cancel) or a write (SetStyle &
//    co. from any thread). It is released once the read side has ended and no
//    write is in flight.
//  * Decisions are made under mu_, Start* calls after releasing it.
class SessionReactor
    : public grpc::ClientBidiReactor<v1::SessionRequest, v1::SessionResponse> {
 public:
  SessionReactor(LiveSession::Options options,
                 std::shared_ptr<grpc::Channel> channel)
      : options_(std::move(options)), channel_(std::move(channel)) {}

  void Start(v1::AnimationService::Stub* stub, v1::SessionRequest open) {
    if (options_.deadline != absl::InfiniteDuration()) {
      context_.set_deadline(DeadlineAfter(options_.deadline));
    }
    stub->async()->Session(&context_, this);
    {
      absl::MutexLock lock(&mu_);
      write_in_flight_ = true;
      current_write_ = std::move(open);
    }
    StartWrite(&current_write_);
    StartRead(&response_);
    AddHold();
    StartCall();
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      bool release = false;
      {
        absl::MutexLock lock(&mu_);
        reading_done_ = true;
        release = ReleaseHoldLocked();
      }
      if (release) RemoveHold();
      return;
    }
    switch (response_.response_case()) {
      case v1::SessionResponse::kStarted: {
        absl::MutexLock lock(&mu_);
        started_ = std::move(*response_.mutable_started());
        break;
      }
      case v1::SessionResponse::kFrame: {
        if (options_.on_frame) {
          {
            absl::MutexLock lock(&mu_);
            ++frames_received_;
          }
          options_.on_frame(response_.frame());
          break;
        }
        bool park = false;
        {
          absl::MutexLock lock(&mu_);
          frames_.push_back(std::move(*response_.mutable_frame()));
          ++frames_received_;
          park =
              !cancelled_ &&
              frames_.size() >= static_cast<size_t>(options_.max_queued_frames);
          read_parked_ = park;
        }
        if (park) return;  // NextFrame or Cancel restarts the read
        break;
      }
      case v1::SessionResponse::kEvent: {
        const v1::SessionEvent& event = response_.event();
        {
          absl::MutexLock lock(&mu_);
          frames_held_back_ =
              std::max<uint64_t>(frames_held_back_, event.frames_held_back());
          if (!options_.on_event) {
            events_.push_back(event);
            if (events_.size() > kMaxKeptEvents) events_.pop_front();
          }
        }
        if (options_.on_event) options_.on_event(event);
        break;
      }
      default:
        break;
    }
    StartRead(&response_);
  }

  void OnWriteDone(bool ok) override {
    bool start = false;
    bool release = false;
    {
      absl::MutexLock lock(&mu_);
      if (!ok) writes_failed_ = true;
      if (!ok || reading_done_ || cancelled_ || pending_writes_.empty()) {
        pending_writes_.clear();
        write_in_flight_ = false;
      } else {
        current_write_ = std::move(pending_writes_.front());
        pending_writes_.pop_front();
        start = true;
      }
      release = ReleaseHoldLocked();
    }
    if (start) StartWrite(&current_write_);
    if (release) RemoveHold();
  }

  void OnDone(const grpc::Status& status) override {
    {
      absl::MutexLock lock(&mu_);
      final_status_ = FromGrpcStatus(status);
      reading_done_ = true;
      call_done_ = true;
    }
    done_.Notify();  // the last thing: the owner may delete this after it
  }

  absl::Status Send(v1::SessionRequest request, bool closes) {
    {
      absl::MutexLock lock(&mu_);
      if (reading_done_ || call_done_) {
        return absl::FailedPreconditionError("the session has ended");
      }
      if (cancelled_) {
        return absl::FailedPreconditionError("the session was cancelled");
      }
      if (closed_) {
        return absl::FailedPreconditionError("the session was closed");
      }
      if (writes_failed_) {
        return absl::FailedPreconditionError("the session stream is closing");
      }
      if (closes) closed_ = true;
      if (write_in_flight_) {
        if (pending_writes_.size() >= kMaxPendingWrites) {
          return absl::ResourceExhaustedError(
              absl::StrCat(kMaxPendingWrites,
                           " session updates are already waiting to be sent"));
        }
        pending_writes_.push_back(std::move(request));
        return absl::OkStatus();
      }
      write_in_flight_ = true;
      current_write_ = std::move(request);
    }
    StartWrite(&current_write_);
    return absl::OkStatus();
  }

  void Cancel() {
    bool restart_read = false;
    {
      absl::MutexLock lock(&mu_);
      if (call_done_) return;
      cancelled_ = true;
      if (read_parked_) {
        read_parked_ = false;
        restart_read = true;
      }
    }
    context_.TryCancel();
    if (restart_read) StartRead(&response_);
  }

  absl::StatusOr<v1::SessionStarted> WaitStarted(absl::Duration timeout) {
    const absl::Time deadline = absl::Now() + timeout;
    {
      absl::MutexLock lock(&mu_);
      mu_.AwaitWithDeadline(absl::Condition(
                                +[](SessionReactor* r) {
                                  r->mu_.AssertHeld();
                                  return r->started_.has_value() ||
                                         r->reading_done_;
                                },
                                this),
                            deadline);
      if (started_.has_value()) return *started_;
      if (!reading_done_) {
        return absl::DeadlineExceededError(
            absl::StrCat("no SessionStarted from the server within ",
                         absl::FormatDuration(timeout)));
      }
    }
    // The stream ended before it started: report how the call ended.
    if (!done_.WaitForNotificationWithDeadline(deadline)) {
      return absl::DeadlineExceededError(
          "the session stream ended without SessionStarted");
    }
    absl::MutexLock lock(&mu_);
    if (!final_status_.ok()) return final_status_;
    return absl::InternalError(
        "the session ended with OK before the server sent SessionStarted");
  }

  bool NextFrame(v1::Frame* frame, absl::Duration timeout) {
    if (options_.on_frame) return false;
    bool restart_read = false;
    {
      absl::MutexLock lock(&mu_);
      mu_.AwaitWithTimeout(absl::Condition(
                               +[](SessionReactor* r) {
                                 r->mu_.AssertHeld();
                                 return !r->frames_.empty() || r->reading_done_;
                               },
                               this),
                           timeout);
      if (frames_.empty()) return false;
      *frame = std::move(frames_.front());
      frames_.pop_front();
      if (read_parked_ &&
          frames_.size() < static_cast<size_t>(options_.max_queued_frames)) {
        read_parked_ = false;
        restart_read = true;
      }
    }
    if (restart_read) StartRead(&response_);
    return true;
  }

  bool finished() const {
    absl::MutexLock lock(&mu_);
    return reading_done_ && frames_.empty();
  }

  absl::Status Await() {
    done_.WaitForNotification();
    absl::MutexLock lock(&mu_);
    return final_status_;
  }

  std::optional<absl::Status> AwaitFor(absl::Duration timeout) {
    if (!done_.WaitForNotificationWithTimeout(timeout)) return std::nullopt;
    absl::MutexLock lock(&mu_);
    return final_status_;
  }

  std::vector<v1::SessionEvent> TakeEvents() {
    absl::MutexLock lock(&mu_);
    std::vector<v1::SessionEvent> events(events_.begin(), events_.end());
    events_.clear();
    return events;
  }

  uint64_t frames_received() const {
    absl::MutexLock lock(&mu_);
    return frames_received_;
  }

  uint64_t frames_held_back() const {
    absl::MutexLock lock(&mu_);
    return frames_held_back_;
  }

 private:
  bool ReleaseHoldLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
    if (reading_done_ && !write_in_flight_ && !hold_released_) {
      hold_released_ = true;
      return true;
    }
    return false;
  }

  const LiveSession::Options options_;
  const std::shared_ptr<grpc::Channel> channel_;  // keeps the channel alive
  grpc::ClientContext context_;
  // Owned by the outstanding (or parked) read.
  v1::SessionResponse response_;
  // Owned by the write in flight; assigned under mu_ before StartWrite.
  v1::SessionRequest current_write_;

  mutable absl::Mutex mu_;
  std::deque<v1::SessionRequest> pending_writes_ ABSL_GUARDED_BY(mu_);
  bool write_in_flight_ ABSL_GUARDED_BY(mu_) = false;
  bool writes_failed_ ABSL_GUARDED_BY(mu_) = false;
  bool closed_ ABSL_GUARDED_BY(mu_) = false;
  bool cancelled_ ABSL_GUARDED_BY(mu_) = false;
  bool reading_done_ ABSL_GUARDED_BY(mu_) = false;
  bool read_parked_ ABSL_GUARDED_BY(mu_) = false;
  bool hold_released_ ABSL_GUARDED_BY(mu_) = false;
  bool call_done_ ABSL_GUARDED_BY(mu_) = false;
  std::optional<v1::SessionStarted> started_ ABSL_GUARDED_BY(mu_);
  std::deque<v1::Frame> frames_ ABSL_GUARDED_BY(mu_);
  std::deque<v1::SessionEvent> events_ ABSL_GUARDED_BY(mu_);
  uint64_t frames_received_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t frames_held_back_ ABSL_GUARDED_BY(mu_) = 0;
  absl::Status final_status_ ABSL_GUARDED_BY(mu_);
  absl::Notification done_;
};

}  // namespace internal

// LiveSession.

LiveSession::LiveSession(std::unique_ptr<internal::SessionReactor> reactor)
    : reactor_(std::move(reactor)) {}

LiveSession::~LiveSession() {
  reactor_->Cancel();
  reactor_->Await().IgnoreError();
}

absl::StatusOr<v1::SessionStarted> LiveSession::WaitStarted(
    absl::Duration timeout) {
  return reactor_->WaitStarted(timeout);
}

bool LiveSession::NextFrame(v1::Frame* frame, absl::Duration timeout) {
  return reactor_->NextFrame(frame, timeout);
}

bool LiveSession::finished() const { return reactor_->finished(); }

absl::Status LiveSession::SetStyle(const StyleWeights& weights,
                                   absl::Duration transition,
                                   uint64_t at_frame) {
  absl::Status valid = ValidateStyleWeights(weights);
  if (!valid.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("SetStyle: ", valid.message()));
  }
  if (transition < absl::ZeroDuration() ||
      transition == absl::InfiniteDuration()) {
    return absl::InvalidArgumentError(
        absl::StrCat("SetStyle: transition ", absl::FormatDuration(transition),
                     " must be finite and >= 0"));
  }
  v1::SessionRequest request;
  v1::StyleUpdate* update = request.mutable_style();
  AddStyleWeights(weights, update->mutable_style());
  update->set_transition_seconds(
      static_cast<float>(absl::ToDoubleSeconds(transition)));
  update->set_at_frame(at_frame);
  return reactor_->Send(std::move(request), /*closes=*/false);
}

absl::Status LiveSession::SetGoal(const v1::LocomotionGoal& goal,
                                  uint64_t at_frame) {
  if (goal.target_case() == v1::LocomotionGoal::TARGET_NOT_SET) {
    return absl::InvalidArgumentError(
        "SetGoal: the goal sets none of walk_to, walk_along, walk_on, stop or "
        "start");
  }
  v1::SessionRequest request;
  *request.mutable_goal()->mutable_goal() = goal;
  request.mutable_goal()->set_at_frame(at_frame);
  return reactor_->Send(std::move(request), /*closes=*/false);
}

namespace {
v1::SessionRequest ControlRequest(v1::Control::Action action) {
  v1::SessionRequest request;
  request.mutable_control()->set_action(action);
  return request;
}
}  // namespace

absl::Status LiveSession::Pause() {
  return reactor_->Send(ControlRequest(v1::Control::ACTION_PAUSE), false);
}

absl::Status LiveSession::Resume() {
  return reactor_->Send(ControlRequest(v1::Control::ACTION_RESUME), false);
}

absl::Status LiveSession::Close() {
  return reactor_->Send(ControlRequest(v1::Control::ACTION_CLOSE), true);
}

void LiveSession::Cancel() { reactor_->Cancel(); }

absl::Status LiveSession::Await() { return reactor_->Await(); }

std::optional<absl::Status> LiveSession::AwaitFor(absl::Duration timeout) {
  return reactor_->AwaitFor(timeout);
}

std::vector<v1::SessionEvent> LiveSession::TakeEvents() {
  return reactor_->TakeEvents();
}

uint64_t LiveSession::frames_received() const {
  return reactor_->frames_received();
}

uint64_t LiveSession::frames_held_back() const {
  return reactor_->frames_held_back();
}

absl::Status Validate(const LiveSession::Options& options) {
  if (options.model_id.empty()) {
    return ConfigurationError("LiveSession::Options::model_id", "\"\"",
                              "not empty");
  }
  absl::Status style = ValidateStyleWeights(options.style);
  if (!style.ok()) {
    return ConfigurationError(
        "LiveSession::Options::style",
        ValueOrEmptyQuotes(FormatStyleWeights(options.style)),
        absl::StrCat("valid style weights (", style.message(), ")"));
  }
  if (!v1::InterpolationMode_IsValid(options.mode)) {
    return ConfigurationError("LiveSession::Options::mode",
                              absl::StrCat(static_cast<int>(options.mode)),
                              "an InterpolationMode");
  }
  if (!v1::Pacing_IsValid(options.pacing)) {
    return ConfigurationError("LiveSession::Options::pacing",
                              absl::StrCat(static_cast<int>(options.pacing)),
                              "a Pacing");
  }
  if (!v1::CoordinateSystem_IsValid(options.coordinates)) {
    return ConfigurationError(
        "LiveSession::Options::coordinates",
        absl::StrCat(static_cast<int>(options.coordinates)),
        "a CoordinateSystem");
  }
  if (options.seed_offset < 0) {
    return ConfigurationError("LiveSession::Options::seed_offset",
                              absl::StrCat(options.seed_offset), ">= 0");
  }
  if (options.raw_motion && options.hold_planted_feet) {
    return ConfigurationError(
        "LiveSession::Options::hold_planted_feet", "true",
        "false with raw_motion (a stage of the foot-contact cleanup, which "
        "raw_motion turns off)");
  }
  RETURN_IF_ERROR(ValidateGibbsIterations("LiveSession::Options",
                                          options.gibbs_iterations));
  if (options.max_queued_frames < 1) {
    return ConfigurationError("LiveSession::Options::max_queued_frames",
                              absl::StrCat(options.max_queued_frames), ">= 1");
  }
  if (options.deadline <= absl::ZeroDuration()) {
    return ConfigurationError("LiveSession::Options::deadline",
                              absl::FormatDuration(options.deadline), "> 0");
  }
  return absl::OkStatus();
}

v1::SessionRequest ToOpenRequest(const LiveSession::Options& options) {
  v1::SessionRequest request;
  v1::OpenSession* open = request.mutable_open();
  open->set_model_id(options.model_id);
  AddStyleWeights(options.style, open->mutable_style());
  open->set_mode(options.mode);
  v1::Seed* seed = open->mutable_seed();
  seed->set_clip(options.seed_clip);
  seed->set_offset(options.seed_offset);
  for (const v1::PoseFrame& frame : options.seed_frames) {
    *seed->add_frames() = frame;
  }
  open->set_pacing(options.pacing);
  open->set_frame_limit(options.frame_limit);
  if (options.rng_seed.has_value()) {
    open->mutable_rng_seed()->set_value(*options.rng_seed);
  }
  open->set_coordinates(options.coordinates);
  open->set_include_exp_map(options.include_exp_map);
  open->set_include_world_positions(options.include_world_positions);
  open->set_gibbs_iterations(options.gibbs_iterations);
  open->set_raw_motion(options.raw_motion);
  open->set_hold_planted_feet(options.hold_planted_feet);
  open->set_rig(options.rig);
  if (options.goal.has_value()) *open->mutable_goal() = *options.goal;
  return request;
}

absl::Status Validate(const BakeOptions& options) {
  if (options.model_id.empty()) {
    return ConfigurationError("BakeOptions::model_id", "\"\"", "not empty");
  }
  absl::Status schedule = ValidateStyleSchedule(options.schedule);
  if (!schedule.ok()) {
    return ConfigurationError(
        "BakeOptions::schedule",
        ValueOrEmptyQuotes(FormatStyleSchedule(options.schedule)),
        absl::StrCat("a valid style schedule (", schedule.message(), ")"));
  }
  if (options.duration <= absl::ZeroDuration() ||
      options.duration == absl::InfiniteDuration()) {
    return ConfigurationError("BakeOptions::duration",
                              absl::FormatDuration(options.duration),
                              "finite and > 0");
  }
  if (options.seed_offset < 0) {
    return ConfigurationError("BakeOptions::seed_offset",
                              absl::StrCat(options.seed_offset), ">= 0");
  }
  RETURN_IF_ERROR(
      ValidateGibbsIterations("BakeOptions", options.gibbs_iterations));
  if (options.raw_motion && options.hold_planted_feet) {
    return ConfigurationError(
        "BakeOptions::hold_planted_feet", "true",
        "false with raw_motion (a stage of the foot-contact cleanup, which "
        "raw_motion turns off)");
  }
  return absl::OkStatus();
}

v1::BakeRequest ToBakeRequest(const BakeOptions& options) {
  v1::BakeRequest request;
  request.set_model_id(options.model_id);
  request.set_mode(options.mode);
  for (const StyleKeyframe& key : options.schedule) {
    v1::StyleKey* k = request.add_schedule();
    k->set_time_seconds(absl::ToDoubleSeconds(key.at));
    AddStyleWeights(key.weights, k->mutable_style());
    k->set_transition_seconds(
        static_cast<float>(absl::ToDoubleSeconds(key.transition)));
  }
  request.set_duration_seconds(absl::ToDoubleSeconds(options.duration));
  request.mutable_seed()->set_clip(options.seed_clip);
  request.mutable_seed()->set_offset(options.seed_offset);
  if (options.rng_seed.has_value()) {
    request.mutable_rng_seed()->set_value(*options.rng_seed);
  }
  request.set_coordinates(options.coordinates);
  request.set_include_exp_map(options.include_exp_map);
  request.set_include_world_positions(options.include_world_positions);
  request.set_gibbs_iterations(options.gibbs_iterations);
  request.set_raw_motion(options.raw_motion);
  request.set_hold_planted_feet(options.hold_planted_feet);
  request.set_rig(options.rig);
  for (const auto& [at, goal] : options.goals) {
    v1::GoalKey* key = request.add_goals();
    key->set_time_seconds(absl::ToDoubleSeconds(at));
    *key->mutable_goal() = goal;
  }
  return request;
}

// StyleMotionClient.

namespace {
std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           const ClientOptions& options) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options.max_receive_message_bytes);
  if (!options.tls_server_name.empty())
    args.SetSslTargetNameOverride(options.tls_server_name);
  return grpc::CreateCustomChannel(target,
                                   options.credentials != nullptr
                                       ? options.credentials
                                       : grpc::InsecureChannelCredentials(),
                                   args);
}
}  // namespace

StyleMotionClient::StyleMotionClient(const std::string& target,
                                     const ClientOptions& options)
    : StyleMotionClient(MakeChannel(target, options), options) {}

StyleMotionClient::StyleMotionClient(std::shared_ptr<grpc::Channel> channel,
                                     const ClientOptions& options)
    : options_(options),
      channel_(std::move(channel)),
      stub_(v1::AnimationService::NewStub(channel_)) {}

absl::StatusOr<std::vector<v1::ModelInfo>> StyleMotionClient::ListModels()
    const {
  grpc::ClientContext context;
  context.set_deadline(DeadlineAfter(options_.rpc_timeout));
  v1::ListModelsResponse response;
  RETURN_IF_ERROR(FromGrpcStatus(
      stub_->ListModels(&context, v1::ListModelsRequest(), &response)));
  return std::vector<v1::ModelInfo>(response.models().begin(),
                                    response.models().end());
}

absl::StatusOr<v1::ModelInfo> StyleMotionClient::DescribeModel(
    const std::string& model_id) const {
  grpc::ClientContext context;
  context.set_deadline(DeadlineAfter(options_.rpc_timeout));
  v1::DescribeModelRequest request;
  request.set_model_id(model_id);
  v1::ModelInfo response;
  RETURN_IF_ERROR(
      FromGrpcStatus(stub_->DescribeModel(&context, request, &response)));
  return response;
}

absl::StatusOr<v1::BakeResponse> StyleMotionClient::Bake(
    const BakeOptions& options) const {
  RETURN_IF_ERROR(Validate(options));
  grpc::ClientContext context;
  context.set_deadline(DeadlineAfter(options_.bake_timeout));
  v1::BakeResponse response;
  RETURN_IF_ERROR(
      FromGrpcStatus(stub_->Bake(&context, ToBakeRequest(options), &response)));
  return response;
}

absl::StatusOr<std::unique_ptr<LiveSession>> StyleMotionClient::OpenSession(
    LiveSession::Options options) const {
  RETURN_IF_ERROR(Validate(options));
  v1::SessionRequest open = ToOpenRequest(options);
  auto reactor =
      std::make_unique<internal::SessionReactor>(std::move(options), channel_);
  reactor->Start(stub_.get(), std::move(open));
  return std::unique_ptr<LiveSession>(new LiveSession(std::move(reactor)));
}

bool StyleMotionClient::WaitForConnected(absl::Duration timeout) const {
  return channel_->WaitForConnected(DeadlineAfter(timeout));
}

}  // namespace stylemotion::client
