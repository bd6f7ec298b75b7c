// Gives freed heap memory back to the system every few seconds (glibc's
// malloc_trim). A burst of hostile streams or oversized messages frees what
// it took when it ends, but glibc keeps free pages in its arenas, so without
// this the server's RSS would stay at the burst's peak.
#ifndef STYLEMOTION_SERVER_MEMORY_TRIMMER_H_
#define STYLEMOTION_SERVER_MEMORY_TRIMMER_H_

#include <thread>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"

namespace stylemotion::server {

class MemoryTrimmer {
 public:
  explicit MemoryTrimmer(absl::Duration interval);
  ~MemoryTrimmer();  // stops and joins the thread
  MemoryTrimmer(const MemoryTrimmer&) = delete;
  MemoryTrimmer& operator=(const MemoryTrimmer&) = delete;

 private:
  void Loop();

  const absl::Duration interval_;
  absl::Mutex mu_;
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  std::thread thread_;
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_MEMORY_TRIMMER_H_
