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

// Per call, not as call credentials: gRPC refuses those on plaintext channels.
void AddBearer(const std::string& token, grpc::ClientContext* context) {
  if (!token.empty()) context->AddMetadata("authorization", "Bearer " + token);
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
                 std::shared_ptr<grpc::Channel> channel,
                 const std::string& bearer_token)
      : options_(std::move(options)), channel_(std::move(channel)) {
    AddBearer(bearer_token, &context_);
  }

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
        if (!response_.started().character_id().empty()) {
          character_starts_.push_back(std::move(*response_.mutable_started()));
        } else {
          started_ = std::move(*response_.mutable_started());
        }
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

  std::vector<v1::SessionStarted> TakeCharacterStarts() {
    absl::MutexLock lock(&mu_);
    return std::exchange(character_starts_, {});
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
  std::vector<v1::SessionStarted> character_starts_ ABSL_GUARDED_BY(mu_);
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
                                   absl::Duration transition, uint64_t at_frame,
                                   const std::string& character_id) {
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
  update->set_character_id(character_id);
  return reactor_->Send(std::move(request), /*closes=*/false);
}

absl::Status LiveSession::AddCharacter(const std::string& character_id,
                                       const Options& options) {
  v1::SessionRequest request;
  v1::AddCharacter* add = request.mutable_add_character();
  add->set_character_id(character_id);
  *add->mutable_open() = ToOpenRequest(options).open();
  return reactor_->Send(std::move(request), /*closes=*/false);
}

absl::Status LiveSession::RemoveCharacter(const std::string& character_id) {
  v1::SessionRequest request;
  request.mutable_remove_character()->set_character_id(character_id);
  return reactor_->Send(std::move(request), /*closes=*/false);
}

absl::Status LiveSession::SetGoal(const v1::LocomotionGoal& goal,
                                  uint64_t at_frame,
                                  const std::string& character_id) {
  if (goal.target_case() == v1::LocomotionGoal::TARGET_NOT_SET) {
    return absl::InvalidArgumentError(
        "SetGoal: the goal sets none of walk_to, walk_along, walk_on, stop or "
        "start");
  }
  v1::SessionRequest request;
  *request.mutable_goal()->mutable_goal() = goal;
  request.mutable_goal()->set_at_frame(at_frame);
  request.mutable_goal()->set_character_id(character_id);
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

std::vector<v1::SessionStarted> LiveSession::TakeCharacterStarts() {
  return reactor_->TakeCharacterStarts();
}

uint64_t LiveSession::frames_received() const {
  return reactor_->frames_received();
}

uint64_t LiveSession::frames_held_back() const {
  return reactor_->frames_held_back();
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
  AddBearer(options_.bearer_token, &context);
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
  AddBearer(options_.bearer_token, &context);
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
  AddBearer(options_.bearer_token, &context);
  v1::BakeResponse response;
  RETURN_IF_ERROR(
      FromGrpcStatus(stub_->Bake(&context, ToBakeRequest(options), &response)));
  return response;
}

absl::StatusOr<std::unique_ptr<LiveSession>> StyleMotionClient::OpenSession(
    LiveSession::Options options) const {
  RETURN_IF_ERROR(Validate(options));
  v1::SessionRequest open = ToOpenRequest(options);
  auto reactor = std::make_unique<internal::SessionReactor>(
      std::move(options), channel_, options_.bearer_token);
  reactor->Start(stub_.get(), std::move(open));
  return std::unique_ptr<LiveSession>(new LiveSession(std::move(reactor)));
}

bool StyleMotionClient::WaitForConnected(absl::Duration timeout) const {
  return channel_->WaitForConnected(DeadlineAfter(timeout));
}

}  // namespace stylemotion::client
