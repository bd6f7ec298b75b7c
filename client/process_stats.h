#ifndef STYLEMOTION_CLIENT_PROCESS_STATS_H_
#define STYLEMOTION_CLIENT_PROCESS_STATS_H_

// What the load tester reads about the server process and the machine, from
// /proc (Linux only, like the load tester).

#include <cstdint>
#include <optional>

#include "absl/time/time.h"

namespace stylemotion::client::loadtest {

struct ProcSample {
  double cpu_seconds = 0;  // utime + stime
  absl::Time when;
};

// CPU time of process `pid` so far; nullopt when /proc/<pid>/stat is gone or
// unreadable.
std::optional<ProcSample> ReadProcStat(int pid);

// VmRSS of process `pid` in KiB, 0 when unreadable.
int64_t ReadRssKib(int pid);

// The 1-minute load average of the machine.
double LoadAverage();

// CPU time (user + system) of this process so far.
double ProcessCpuSeconds();

}  // namespace stylemotion::client::loadtest

#endif  // STYLEMOTION_CLIENT_PROCESS_STATS_H_
