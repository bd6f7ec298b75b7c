// Steps many Generators of one model together: each brings its paths and
// history up to date (Generator::PrepareStep), their chains run as one batch
// (chain_batch.h), and each finishes its own frame (Generator::FinishStep):
// blend, history, decode, root, cleanup. The server steps every session of a
// model on a generation thread through one BatchStepper per tick. A session's
// frames are bit-identical alone and in any batch (chain_batch.h).
#ifndef STYLEMOTION_MODELS_GENERATE_BATCH_STEPPER_H_
#define STYLEMOTION_MODELS_GENERATE_BATCH_STEPPER_H_

#include <memory>
#include <vector>

#include "absl/types/span.h"
#include "models/generate/chain_batch.h"
#include "models/generate/generator.h"
#include "models/model/model.h"

namespace stylemotion {

class BatchStepper {
 public:
  // Capacity: max_sessions generators of max_rows paths in all; a larger
  // Step() grows the buffers once.
  BatchStepper(std::shared_ptr<const StyleModel> model, int max_sessions,
               int max_rows);

  // Steps generators[i] into *frames[i]. Every generator must run model();
  // a generator appears at most once.
  void Step(absl::Span<Generator* const> generators,
            absl::Span<GeneratedFrame* const> frames);

  const StyleModel& model() const { return chains_.model(); }
  int max_sessions() const { return chains_.max_sessions(); }
  int max_rows() const { return chains_.max_rows(); }

 private:
  ChainBatch chains_;
  std::vector<ChainSlot*> slots_;  // per tick, reused
};

}  // namespace stylemotion

#endif  // STYLEMOTION_MODELS_GENERATE_BATCH_STEPPER_H_
