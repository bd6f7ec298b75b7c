#include "client/vmc_sender.h"

#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace stylemotion::client {
namespace {

// A UDP socket connected to "host:port".
absl::StatusOr<int> ConnectUdp(const std::string& target) {
  const size_t colon = target.rfind(':');
  int port = 0;
  if (colon == std::string::npos || colon == 0 ||
      !absl::SimpleAtoi(target.substr(colon + 1), &port) || port < 1 ||
      port > 65535) {
    return absl::InvalidArgumentError(absl::StrCat(
        "VMC target '", target, "' is not host:port (e.g. 127.0.0.1:39539)"));
  }
  std::string host = target.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);  // [::1]:39539
  }
  addrinfo hints = {};
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  if (int e = getaddrinfo(host.c_str(), target.substr(colon + 1).c_str(),
                          &hints, &found);
      e != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "VMC target '", target, "': cannot resolve: ", gai_strerror(e)));
  }
  int fd = socket(found->ai_family, found->ai_socktype, found->ai_protocol);
  if (fd >= 0 && connect(fd, found->ai_addr, found->ai_addrlen) != 0) {
    close(fd);
    fd = -1;
  }
  const int error = errno;
  freeaddrinfo(found);
  if (fd < 0) {
    return absl::UnavailableError(
        absl::StrCat("VMC target '", target,
                     "': cannot open a socket: ", std::strerror(error)));
  }
  return fd;
}

}  // namespace

absl::StatusOr<VmcSender> VmcSender::Open(const std::string& target,
                                          const v1::Skeleton& skeleton,
                                          bool world_check) {
  absl::StatusOr<VmcEncoder> encoder = VmcEncoder::Create(skeleton);
  if (!encoder.ok()) return encoder.status();
  absl::StatusOr<int> socket = ConnectUdp(target);
  if (!socket.ok()) return socket.status();
  return VmcSender(*socket, *std::move(encoder), world_check);
}

VmcSender::VmcSender(VmcSender&& other) noexcept
    : socket_(std::exchange(other.socket_, -1)),
      encoder_(std::move(other.encoder_)),
      world_check_(other.world_check_),
      frames_sent_(other.frames_sent_) {}

VmcSender::~VmcSender() {
  if (socket_ >= 0) close(socket_);
}

absl::Status VmcSender::Send(const v1::Frame& frame) {
  absl::StatusOr<std::string> bundle = encoder_.Encode(frame, world_check_);
  if (!bundle.ok()) return bundle.status();
  // A receiver that is not there yet refuses (ECONNREFUSED on a connected UDP
  // socket): the next frame tries again, as VMC senders do.
  if (send(socket_, bundle->data(), bundle->size(), 0) < 0 &&
      errno != ECONNREFUSED) {
    return absl::UnavailableError(
        absl::StrCat("VMC send failed: ", std::strerror(errno)));
  }
  ++frames_sent_;
  return absl::OkStatus();
}

}  // namespace stylemotion::client
