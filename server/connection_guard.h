// A guard in front of gRPC's transport for plaintext listening: it accepts the
// connections itself, hands each to gRPC through a socket pair
// (grpc::AddInsecureChannelFromFd) and forwards the bytes both ways on one
// thread, reading the client's HTTP/2 frames as they pass
// (http2_frames.h). A connection that resets more streams a second than the
// bound (the "rapid reset" attack, CVE-2023-44487, which Debian 12's gRPC
// 1.51 does not bound), or that does not speak HTTP/2, gets GOAWAY
// ENHANCE_YOUR_CALM and is closed: gRPC sees its end and cancels its calls.
// So is one that announces more message bytes at once than it may send.
// Frames from gRPC are forwarded whole, so the GOAWAY lands on a frame
// boundary. See docs/design/hostile_clients.md.
#ifndef STYLEMOTION_SERVER_CONNECTION_GUARD_H_
#define STYLEMOTION_SERVER_CONNECTION_GUARD_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"

namespace stylemotion::server {

struct ConnectionGuardOptions {
  // RST_STREAM frames a connection may send in one second.
  int max_stream_resets_per_second = 200;
  // A connection whose announced gRPC messages (their 5-byte prefixes, read
  // before the messages) add up to more than this, not yet received, is
  // refused: gRPC 1.51 reads each message whole before refusing one over
  // --max_message_bytes, which it then does with RESOURCE_EXHAUSTED, so a
  // single oversized message still gets its clear status.
  uint64_t max_message_bytes_in_flight = 64 << 20;
  // Bytes buffered per direction per connection before the guard stops
  // reading that direction's source (flow control passes through).
  size_t max_buffered_bytes = 4 << 20;
};

class ConnectionGuard {
 public:
  // Listens on `address` (host:port; port 0 picks a free one) and gives
  // gRPC its end of each accepted connection with `hand_over(fd)`.
  // UNAVAILABLE when the address cannot be bound.
  static absl::StatusOr<std::unique_ptr<ConnectionGuard>> Start(
      const std::string& address, const ConnectionGuardOptions& options,
      std::function<void(int fd)> hand_over);
  // Stops and closes every connection.
  ~ConnectionGuard();
  ConnectionGuard(const ConnectionGuard&) = delete;
  ConnectionGuard& operator=(const ConnectionGuard&) = delete;

  int port() const { return port_; }
  // Stops accepting; connections already open go on (a graceful shutdown).
  void StopAccepting();
  // Connections closed for too many resets or for not speaking HTTP/2.
  int64_t connections_refused() const { return connections_refused_.load(); }
  // The client behind gRPC's peer string of a connection the guard handed
  // over ("fd:13" -> "ipv4:10.0.0.7:51234"); other peers as they are.
  std::string PeerOf(const std::string& grpc_peer) const;

 private:
  struct Connection;
  ConnectionGuard(const ConnectionGuardOptions& options,
                  std::function<void(int fd)> hand_over);
  void Loop();
  void Accept();
  void OnReadable(Connection& c, bool client_side);
  void Flush(Connection& c);
  void CheckClient(Connection& c);
  void Refuse(Connection& c, const std::string& why);
  void UpdateInterest(Connection& c);
  void Close(uint64_t id);

  const ConnectionGuardOptions options_;
  const std::function<void(int fd)> hand_over_;
  int listen_fd_ = -1;
  int epoll_fd_ = -1;
  int wake_fd_ = -1;  // an eventfd: stop and StopAccepting
  int port_ = 0;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> stop_accepting_{false};
  std::atomic<int64_t> connections_refused_{0};
  uint64_t next_id_ = 1;
  std::map<uint64_t, std::unique_ptr<Connection>> connections_;  // Loop only
  // gRPC's peer string of each open connection's handed-over end -> the
  // client's address.
  mutable absl::Mutex peers_mu_;
  std::map<std::string, std::string> peers_ ABSL_GUARDED_BY(peers_mu_);
  std::thread thread_;
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_CONNECTION_GUARD_H_
