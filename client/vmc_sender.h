// Sends a session's frames to a VMC receiver over UDP (vmc_encoder.h), one
// OSC bundle per frame as it arrives; the CLI's `vmc` command uses it.
#ifndef STYLEMOTION_CLIENT_VMC_SENDER_H_
#define STYLEMOTION_CLIENT_VMC_SENDER_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "client/vmc_encoder.h"
#include "stylemotion/v1/animation.pb.h"

namespace stylemotion::client {

class VmcSender {
 public:
  // `target` is "host:port" (a numeric IPv4 or IPv6 address, or a name);
  // `skeleton` as VmcEncoder::Create takes it.
  static absl::StatusOr<VmcSender> Open(const std::string& target,
                                        const v1::Skeleton& skeleton,
                                        bool world_check);
  VmcSender(VmcSender&& other) noexcept;
  VmcSender& operator=(VmcSender&&) = delete;
  ~VmcSender();

  absl::Status Send(const v1::Frame& frame);
  int64_t frames_sent() const { return frames_sent_; }

 private:
  VmcSender(int socket, VmcEncoder encoder, bool world_check)
      : socket_(socket),
        encoder_(std::move(encoder)),
        world_check_(world_check) {}
  int socket_ = -1;
  VmcEncoder encoder_;
  bool world_check_ = false;
  int64_t frames_sent_ = 0;
};

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_VMC_SENDER_H_
