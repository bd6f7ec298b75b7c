// What a client can send the server, from the parsing of the request to the
// frames it gets back, against the default models. The first byte picks the
// message: 'o' a SessionRequest and 'b' a BakeRequest in protobuf text format
// (the committed seeds), 'O' and 'B' the same in binary; anything else is a
// binary SessionRequest. Every request is either refused with a message or
// goes on: an open runs its session for a few frames, a style update is
// applied to a session mid-stream, a control is parsed, and a bake runs (at
// most kBakeFramesRun frames of kMaxBakeGibbs iterations, so each input stays
// quick and the run is deterministic). Every frame sent must be finite.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "absl/time/time.h"
#include "google/protobuf/stubs/logging.h"
#include "google/protobuf/text_format.h"
#include "models/generate/generator.h"
#include "server/bake.h"
#include "server/conversions.h"
#include "server/frame_output.h"
#include "server/model_registry.h"
#include "server/requests.h"
#include "tests/fuzz/fuzz_target.h"

namespace {

namespace v1 = ::stylemotion::v1;
using stylemotion::GeneratedFrame;
using stylemotion::Generator;
namespace server = stylemotion::server;

const server::ModelRegistry* registry = nullptr;
// Every session's chains run in every tick: the server's default cap, and a
// frame bound for bakes far below the server's so one input stays quick.
constexpr int kMaxSessionGibbs = 300;
constexpr int64_t kMaxBakeFrames = 300;
constexpr int64_t kBakeFramesRun = 30;
constexpr int kMaxBakeGibbs = 20;
constexpr int kSessionFrames = 3;

// A refusal must say why; FUZZ_VERBOSE=1 prints it (to check the seeds).
void Refused(const absl::Status& status) {
  FUZZ_CHECK(!status.ok() && !status.message().empty());
  if (std::getenv("FUZZ_VERBOSE") != nullptr) {
    std::fprintf(stderr, "refused: %s\n", status.ToString().c_str());
  }
}

void CheckFinite(const v1::Frame& frame) {
  auto finite = [](float v) { return std::isfinite(v); };
  FUZZ_CHECK(finite(frame.root_position().x()) &&
             finite(frame.root_position().y()) &&
             finite(frame.root_position().z()));
  for (const v1::Quat& q : frame.joint_rotations()) {
    FUZZ_CHECK(finite(q.w()) && finite(q.x()) && finite(q.y()) &&
               finite(q.z()));
  }
  for (float v : frame.exp_map()) FUZZ_CHECK(finite(v));
  for (const v1::Vec3& p : frame.world_positions()) {
    FUZZ_CHECK(finite(p.x()) && finite(p.y()) && finite(p.z()));
  }
}

// The model every style update and control goes to when there is no open.
const server::HostedModel& DefaultModel() { return registry->models().front(); }

void RunSession(const server::SessionConfig& config,
                const v1::SessionRequest* then) {
  absl::StatusOr<std::unique_ptr<Generator>> generator =
      Generator::Create(config.model, config.generator);
  // SessionConfigFromProto checks everything Generator::Create does, so a
  // config it passed must make a generator.
  FUZZ_CHECK(generator.ok());
  v1::SessionStarted started;
  server::FillStarted("fuzz", config, 100, 1, &started);
  for (int t = 0; t < kSessionFrames; ++t) {
    if (t == 1 && then != nullptr && then->has_style()) {
      absl::StatusOr<server::StyleChange> change =
          server::StyleChangeFromProto(then->style(), *config.model);
      if (!change.ok()) {
        Refused(change.status());
      } else {
        (*generator)->SetStyle(change->target);
      }
    }
    GeneratedFrame frame;
    (*generator)->Step(&frame);
    v1::Frame out;
    server::FillFrame(*config.model, frame, config.frame, &out);
    CheckFinite(out);
  }
}

void HandleSession(const v1::SessionRequest& request) {
  if (request.has_open()) {
    absl::StatusOr<server::SessionConfig> config =
        server::SessionConfigFromProto(request.open(), *registry,
                                       kMaxSessionGibbs);
    if (!config.ok()) return Refused(config.status());
    RunSession(*config, nullptr);
    return;
  }
  if (request.has_style()) {
    // A style update to a session opened with the defaults.
    v1::OpenSession open;
    open.set_model_id(DefaultModel().id);
    open.add_style()->set_style(DefaultModel().model->style_names.front());
    open.mutable_style(0)->set_weight(1);
    open.set_gibbs_iterations(2);
    absl::StatusOr<server::SessionConfig> config =
        server::SessionConfigFromProto(open, *registry, kMaxSessionGibbs);
    FUZZ_CHECK(config.ok());
    RunSession(*config, &request);
    return;
  }
  if (request.has_control()) {
    absl::StatusOr<server::ControlAction> action =
        server::ControlActionFromProto(request.control());
    if (!action.ok()) Refused(action.status());
  }
}

void HandleBake(const v1::BakeRequest& request) {
  absl::StatusOr<server::BakeSpec> spec =
      server::BakeSpecFromProto(request, *registry, kMaxBakeFrames);
  if (!spec.ok()) return Refused(spec.status());
  spec->frames = std::min(spec->frames, kBakeFramesRun);
  if (spec->generator.gibbs_iterations == 0 ||
      spec->generator.gibbs_iterations > kMaxBakeGibbs) {
    spec->generator.gibbs_iterations = kMaxBakeGibbs;
  }
  int64_t frames = 0;
  const absl::Status status = server::RunBake(
      *spec, absl::InfiniteFuture(), [] { return absl::OkStatus(); },
      [&](const GeneratedFrame& frame) {
        v1::Frame out;
        server::FillFrame(*spec->model, frame, spec->frame, &out);
        CheckFinite(out);
        ++frames;
        return absl::OkStatus();
      });
  FUZZ_CHECK(status.ok());
  FUZZ_CHECK(frames == spec->frames);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // Protobuf logs every invalid-UTF-8 string and text-format mistake; the
  // inputs are full of them.
  google::protobuf::SetLogHandler(nullptr);
  const char* dir = std::getenv("STYLEMOTION_MODELS_DIR");
  absl::StatusOr<std::unique_ptr<server::ModelRegistry>> loaded =
      server::ModelRegistry::LoadDirectory(dir != nullptr ? dir
                                                          : STYLEMOTION_MODELS);
  FUZZ_CHECK(loaded.ok());
  registry = loaded->release();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const char kind = static_cast<char>(data[0]);
  const std::string body(reinterpret_cast<const char*>(data) + 1, size - 1);
  const std::string whole(reinterpret_cast<const char*>(data), size);
  if (kind == 'b' || kind == 'B') {
    v1::BakeRequest request;
    const bool parsed =
        kind == 'b'
            ? google::protobuf::TextFormat::ParseFromString(body, &request)
            : request.ParseFromString(body);
    if (parsed) HandleBake(request);
    if (!parsed && std::getenv("FUZZ_VERBOSE") != nullptr) {
      std::fprintf(stderr, "not a BakeRequest\n");
    }
    return 0;
  }
  v1::SessionRequest request;
  bool parsed = false;
  if (kind == 'o') {
    parsed = google::protobuf::TextFormat::ParseFromString(body, &request);
  } else {
    parsed = request.ParseFromString(kind == 'O' ? body : whole);
  }
  if (parsed) HandleSession(request);
  if (!parsed && std::getenv("FUZZ_VERBOSE") != nullptr) {
    std::fprintf(stderr, "not a SessionRequest\n");
  }
  return 0;
}
