// stylemotion.v1.AnimationService as a thin callback-API adapter (style guide
// section 6): discovery answers straight from the registry, Bake runs on a
// small WorkerPool, and each Session stream gets one reactor that converts
// requests (requests.h), posts them to the Scheduler and writes what the
// session's Outbox holds.
#ifndef STYLEMOTION_SERVER_SERVICE_H_
#define STYLEMOTION_SERVER_SERVICE_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "server/model_registry.h"
#include "server/outbox.h"
#include "server/scheduler.h"
#include "server/tenant_quota.h"
#include "server/tenant_tokens.h"
#include "server/worker_pool.h"
#include "stylemotion/v1/animation.grpc.pb.h"

namespace stylemotion::server {

struct ServiceOptions {
  SchedulerOptions scheduler;
  // gRPC's peer string -> the client's address for the audit lines (the
  // connection guard's; unset: as gRPC says).
  std::function<std::string(const std::string&)> peer_name;
  Outbox::Options outbox;
  int bake_workers = 2;
  int bake_queue = 4;  // bakes waiting for a worker; beyond: RESOURCE_EXHAUSTED
  absl::Duration max_bake = absl::Seconds(30);
  int64_t max_message_bytes = 4 << 20;     // bounds a Bake response
  int max_session_gibbs_iterations = 300;  // ServerOptions has the why
  int max_characters_per_stream = 16;  // crowds (SessionRequest.add_character)
  int max_streams = 512;               // Session streams at once, opened or not
  // Tenants (tenant_tokens.h): null, every caller is the tenant "".
  std::shared_ptr<TenantTokens> tokens;
  int max_sessions_per_tenant = 0;  // Session streams a tenant may hold; 0: any
  int max_bakes_per_tenant = 0;     // bakes a tenant may have at once; 0: any
};

// The generated callback service with every method raw (ByteBuffer in and
// out), so that a request that does not parse gets INVALID_ARGUMENT
// (raw_messages.h says why). The wire format is the proto's.
using AnimationCallbackService =
    ::stylemotion::v1::AnimationService::WithRawCallbackMethod_ListModels<
        ::stylemotion::v1::AnimationService::
            WithRawCallbackMethod_DescribeModel<
                ::stylemotion::v1::AnimationService::
                    WithRawCallbackMethod_Session<
                        ::stylemotion::v1::AnimationService::
                            WithRawCallbackMethod_Bake<
                                ::stylemotion::v1::AnimationService::
                                    Service>>>>;

class AnimationServiceImpl final : public AnimationCallbackService {
 public:
  // Serves the models of `registry` (not null). Starts the scheduler thread.
  AnimationServiceImpl(std::shared_ptr<const ModelRegistry> registry,
                       const ServiceOptions& options);
  ~AnimationServiceImpl() override;

  // Refuses new sessions and bakes (UNAVAILABLE), ends every open stream with
  // UNAVAILABLE "server shutting down" and joins the scheduler and the bake
  // workers.
  void Shutdown();

  // The models hosted now. Thread-safe; the registry stays valid while held.
  std::shared_ptr<const ModelRegistry> models() const
      ABSL_LOCKS_EXCLUDED(registry_mu_);
  // Hosts `registry` (not null) from now on: new sessions, bakes and
  // discovery see it; open sessions and running bakes keep the model they
  // started with. A model no longer hosted is freed when its last session or
  // bake ends.
  void ReplaceModels(std::shared_ptr<const ModelRegistry> registry)
      ABSL_LOCKS_EXCLUDED(registry_mu_);

  // Sessions holding a scheduler slot.
  int active_sessions() const { return scheduler_.active_sessions(); }
  SchedulerStats stats() const { return scheduler_.stats(); }
  // The streams' latencies so far (latency_histogram.h).
  const StreamLatencies& stream_latencies() const {
    return *options_.outbox.latencies;
  }
  int64_t bakes_ok() const { return bakes_ok_.load(); }
  int64_t bakes_failed() const { return bakes_failed_.load(); }
  int64_t bakes_refused_headroom() const {
    return bakes_refused_headroom_.load();
  }
  // The caller's tenant by its bearer token ("" without tokens);
  // UNAUTHENTICATED otherwise.
  absl::StatusOr<std::string> Authenticate(
      const grpc::CallbackServerContext& context) const;
  // A Session stream of `tenant` starts (false: the tenant is at
  // max_sessions_per_tenant) or ends.
  bool TakeTenantSlot(const std::string& tenant) const;
  void ReleaseTenantSlot(const std::string& tenant) const;

  // Drain: from now on new sessions and bakes are refused with UNAVAILABLE
  // (open sessions go on until Shutdown), and open sessions get a
  // KIND_DRAINING event saying they end within `left`.
  void StartDraining(absl::Duration left) {
    draining_ = true;
    scheduler_.AnnounceDrain(left);
  }
  bool draining() const { return draining_.load(); }
  // The client behind gRPC's peer string (ServiceOptions::peer_name).
  std::string PeerName(const std::string& peer) const {
    return options_.peer_name ? options_.peer_name(peer) : peer;
  }

  // Session streams open now (opened or not), and those refused at
  // ServiceOptions::max_streams so far.
  int streams_open() const { return streams_open_.load(); }
  int64_t streams_refused() const { return streams_refused_.load(); }

  // Request: ListModelsRequest; response: ListModelsResponse.
  grpc::ServerUnaryReactor* ListModels(grpc::CallbackServerContext* context,
                                       const grpc::ByteBuffer* request,
                                       grpc::ByteBuffer* response) override;
  // Request: DescribeModelRequest; response: ModelInfo.
  grpc::ServerUnaryReactor* DescribeModel(grpc::CallbackServerContext* context,
                                          const grpc::ByteBuffer* request,
                                          grpc::ByteBuffer* response) override;
  // Request: BakeRequest; response: BakeResponse.
  grpc::ServerUnaryReactor* Bake(grpc::CallbackServerContext* context,
                                 const grpc::ByteBuffer* request,
                                 grpc::ByteBuffer* response) override;
  // Stream of SessionRequest in, SessionResponse out.
  grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* Session(
      grpc::CallbackServerContext* context) override;

 private:
  // Takes a bake slot if the real-time sessions leave room for a bake
  // (AdmitsBake); RESOURCE_EXHAUSTED with a retry hint otherwise.
  grpc::Status AdmitBake(grpc::CallbackServerContext* context);
  // `options` with SchedulerOptions::model_hosted asking `service`.
  static SchedulerOptions WithModelHosted(SchedulerOptions options,
                                          const AnimationServiceImpl* service);

  mutable absl::Mutex registry_mu_;
  std::shared_ptr<const ModelRegistry> registry_ ABSL_GUARDED_BY(registry_mu_);
  const ServiceOptions options_;
  Scheduler scheduler_;
  WorkerPool bake_pool_;
  std::atomic<int64_t> bakes_ok_{0}, bakes_failed_{0};
  // Bakes admitted and not finished (queued or running), and bakes refused
  // for headroom (AdmitsBake).
  std::atomic<int> bakes_admitted_{0};
  std::atomic<int64_t> bakes_refused_headroom_{0};
  // Every SessionReactor counts itself in here and out in OnDone.
  std::atomic<int> streams_open_{0};
  std::atomic<bool> draining_{false};
  mutable TenantQuota tenant_streams_;
  TenantQuota tenant_bakes_;
  std::atomic<int64_t> streams_refused_{0};
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_SERVICE_H_
