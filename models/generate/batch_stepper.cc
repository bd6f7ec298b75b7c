#include "models/generate/batch_stepper.h"

#include <cassert>
#include <utility>

namespace stylemotion {

BatchStepper::BatchStepper(std::shared_ptr<const StyleModel> model,
                           int max_sessions, int max_rows)
    : chains_(std::move(model), max_sessions, max_rows) {
  slots_.reserve(chains_.max_sessions());
}

void BatchStepper::Step(absl::Span<Generator* const> generators,
                        absl::Span<GeneratedFrame* const> frames) {
  assert(generators.size() == frames.size());
  slots_.clear();
  for (size_t i = 0; i < generators.size(); ++i) {
    assert(&generators[i]->model() == &model());
    slots_.push_back(generators[i]->PrepareStep(frames[i]));
  }
  chains_.Step(slots_);
  for (size_t i = 0; i < generators.size(); ++i)
    generators[i]->FinishStep(frames[i]);
}

}  // namespace stylemotion
