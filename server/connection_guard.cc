#include "server/connection_guard.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "server/http2_frames.h"
#include "server/session_log.h"

namespace stylemotion::server {
namespace {

// A client's address as gRPC names peers: "ipv4:10.0.0.7:51234",
// "ipv6:[::1]:51234".
std::string PeerName(const sockaddr_storage& address) {
  char host[INET6_ADDRSTRLEN] = {};
  if (address.ss_family == AF_INET) {
    const auto& a = reinterpret_cast<const sockaddr_in&>(address);
    inet_ntop(AF_INET, &a.sin_addr, host, sizeof(host));
    return absl::StrCat("ipv4:", host, ":", ntohs(a.sin_port));
  }
  if (address.ss_family == AF_INET6) {
    const auto& a = reinterpret_cast<const sockaddr_in6&>(address);
    inet_ntop(AF_INET6, &a.sin6_addr, host, sizeof(host));
    return absl::StrCat("ipv6:[", host, "]:", ntohs(a.sin6_port));
  }
  return "unknown";
}

constexpr uint64_t kListenTag = 0;
constexpr uint64_t kWakeTag = 1;
constexpr uint32_t kEnhanceYourCalm = 0xb;
constexpr size_t kReadChunk = 64 << 10;
// A refused connection gets this long to take its GOAWAY.
constexpr absl::Duration kGoAwayGrace = absl::Seconds(1);

// "host:port" into a bound, listening socket; -1 with *why set on failure.
int Listen(const std::string& address, int* port, std::string* why) {
  const size_t colon = address.rfind(':');
  if (colon == std::string::npos) {
    *why = "not host:port";
    return -1;
  }
  std::string host = address.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  addrinfo hints = {};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const std::string service = address.substr(colon + 1);
  if (const int rc = getaddrinfo(host.empty() ? nullptr : host.c_str(),
                                 service.c_str(), &hints, &found);
      rc != 0) {
    *why = gai_strerror(rc);
    return -1;
  }
  int fd = -1;
  for (addrinfo* a = found; a != nullptr && fd < 0; a = a->ai_next) {
    fd = socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) continue;
    const int yes = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    if (bind(fd, a->ai_addr, a->ai_addrlen) != 0 || listen(fd, 1024) != 0) {
      *why = std::strerror(errno);
      close(fd);
      fd = -1;
    }
  }
  freeaddrinfo(found);
  if (fd < 0) return -1;
  sockaddr_storage bound = {};
  socklen_t length = sizeof(bound);
  getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &length);
  *port = ntohs(bound.ss_family == AF_INET6
                    ? reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port
                    : reinterpret_cast<sockaddr_in*>(&bound)->sin_port);
  return fd;
}

epoll_event Interest(uint32_t events, uint64_t tag) {
  epoll_event event = {};
  event.events = events;
  event.data.u64 = tag;
  return event;
}

// Writes what it can of *out to `fd`; false when the socket failed.
bool WriteSome(int fd, std::string* out) {
  while (!out->empty()) {
    const ssize_t n = send(fd, out->data(), out->size(), MSG_NOSIGNAL);
    if (n > 0) {
      out->erase(0, static_cast<size_t>(n));
    } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      return true;
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else {
      return false;
    }
  }
  return true;
}

}  // namespace

struct ConnectionGuard::Connection {
  uint64_t id = 0;
  int client = -1;        // the TCP connection
  int grpc = -1;          // our end of the pair gRPC has the other end of
  std::string grpc_peer;  // gRPC's peer string of its end ("fd:13")
  Http2ClientReader reader;
  Http2FrameSplitter from_grpc;
  std::string to_grpc, to_client;
  absl::Time window_start = absl::InfinitePast();
  int64_t resets_before_window = 0;
  bool refused = false;  // GOAWAY queued; closing once it is written
  absl::Time refused_at;
  bool ended = false;  // either side ended: flush what is left and close
};

absl::StatusOr<std::unique_ptr<ConnectionGuard>> ConnectionGuard::Start(
    const std::string& address, const ConnectionGuardOptions& options,
    std::function<void(int fd)> hand_over) {
  std::unique_ptr<ConnectionGuard> guard(
      new ConnectionGuard(options, std::move(hand_over)));
  std::string why;
  guard->listen_fd_ = Listen(address, &guard->port_, &why);
  if (guard->listen_fd_ < 0) {
    return absl::UnavailableError(
        absl::StrCat("cannot listen on --address = ", address, ": ", why));
  }
  guard->epoll_fd_ = epoll_create1(EPOLL_CLOEXEC);
  guard->wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  epoll_event listen_event = Interest(EPOLLIN, kListenTag);
  epoll_ctl(guard->epoll_fd_, EPOLL_CTL_ADD, guard->listen_fd_, &listen_event);
  epoll_event wake_event = Interest(EPOLLIN, kWakeTag);
  epoll_ctl(guard->epoll_fd_, EPOLL_CTL_ADD, guard->wake_fd_, &wake_event);
  ConnectionGuard* self = guard.get();
  guard->thread_ = std::thread([self] { self->Loop(); });
  return guard;
}

ConnectionGuard::ConnectionGuard(const ConnectionGuardOptions& options,
                                 std::function<void(int fd)> hand_over)
    : options_(options), hand_over_(std::move(hand_over)) {}

ConnectionGuard::~ConnectionGuard() {
  stopping_ = true;
  const uint64_t one = 1;
  if (wake_fd_ >= 0) write(wake_fd_, &one, sizeof(one));
  if (thread_.joinable()) thread_.join();
  while (!connections_.empty()) Close(connections_.begin()->first);
  for (int fd : {listen_fd_, epoll_fd_, wake_fd_}) {
    if (fd >= 0) close(fd);
  }
}

void ConnectionGuard::StopAccepting() {
  stop_accepting_ = true;
  const uint64_t one = 1;
  write(wake_fd_, &one, sizeof(one));
}

void ConnectionGuard::Loop() {
  epoll_event events[64];
  absl::Time last_sweep = absl::InfinitePast();
  while (!stopping_) {
    const int n = epoll_wait(epoll_fd_, events, 64, 100);
    for (int i = 0; i < n; ++i) {
      const uint64_t tag = events[i].data.u64;
      if (tag == kListenTag) {
        Accept();
        continue;
      }
      if (tag == kWakeTag) {
        uint64_t count;
        read(wake_fd_, &count, sizeof(count));
        if (stop_accepting_ && listen_fd_ >= 0) {
          epoll_ctl(epoll_fd_, EPOLL_CTL_DEL, listen_fd_, nullptr);
          close(listen_fd_);
          listen_fd_ = -1;
        }
        continue;
      }
      auto it = connections_.find(tag >> 1);
      if (it == connections_.end()) continue;
      Connection& c = *it->second;
      const bool client_side = (tag & 1) == 0;
      if (events[i].events & (EPOLLIN | EPOLLHUP | EPOLLERR)) {
        OnReadable(c, client_side);
      }
      Flush(c);
    }
    // Refused connections that did not take their GOAWAY in time.
    const absl::Time now = absl::Now();
    if (now - last_sweep < absl::Milliseconds(100)) continue;
    last_sweep = now;
    for (auto it = connections_.begin(); it != connections_.end();) {
      const uint64_t id = it->first;
      const Connection& c = *it->second;
      ++it;
      if (c.refused && now - c.refused_at > kGoAwayGrace) Close(id);
    }
  }
}

void ConnectionGuard::Accept() {
  while (!stop_accepting_) {
    sockaddr_storage address = {};
    socklen_t length = sizeof(address);
    const int client =
        accept4(listen_fd_, reinterpret_cast<sockaddr*>(&address), &length,
                SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (client < 0) return;  // EAGAIN, or out of descriptors: next time
    int pair[2];
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, pair) != 0) {
      close(client);
      return;
    }
    const int yes = 1;
    setsockopt(client, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof(yes));
    fcntl(pair[0], F_SETFL, fcntl(pair[0], F_GETFL) | O_NONBLOCK);
    fcntl(pair[1], F_SETFL, fcntl(pair[1], F_GETFL) | O_NONBLOCK);
    auto c = std::make_unique<Connection>();
    c->id = next_id_++;
    c->client = client;
    c->grpc = pair[0];
    c->grpc_peer = absl::StrCat("fd:", pair[1]);
    {
      absl::MutexLock lock(&peers_mu_);
      peers_[c->grpc_peer] = PeerName(address);
    }
    epoll_event client_event = Interest(EPOLLIN, c->id << 1);
    epoll_event grpc_event = Interest(EPOLLIN, (c->id << 1) | 1);
    epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, c->client, &client_event);
    epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, c->grpc, &grpc_event);
    connections_.emplace(c->id, std::move(c));
    hand_over_(pair[1]);  // gRPC owns it from here
  }
}

void ConnectionGuard::OnReadable(Connection& c, bool client_side) {
  char buffer[kReadChunk];
  const int fd = client_side ? c.client : c.grpc;
  const ssize_t n = recv(fd, buffer, sizeof(buffer), 0);
  if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) {
    c.ended = true;
    return;
  }
  if (n < 0) return;
  const std::string_view bytes(buffer, static_cast<size_t>(n));
  if (client_side) {
    if (c.refused) return;  // drop what a refused client still sends
    c.reader.Feed(bytes);
    c.to_grpc.append(bytes);
    CheckClient(c);
  } else {
    c.from_grpc.Feed(bytes);
    if (!c.refused) c.to_client.append(c.from_grpc.Take());
  }
}

void ConnectionGuard::CheckClient(Connection& c) {
  const Http2ClientCounts& counts = c.reader.counts();
  if (counts.malformed) return Refuse(c, "not HTTP/2");
  if (counts.message_bytes_in_flight > options_.max_message_bytes_in_flight) {
    return Refuse(c,
                  absl::StrCat("messages of ", counts.message_bytes_in_flight,
                               " bytes announced at once, over ",
                               options_.max_message_bytes_in_flight));
  }
  const absl::Time now = absl::Now();
  if (now - c.window_start >= absl::Seconds(1)) {
    c.window_start = now;
    c.resets_before_window = counts.streams_reset;
  }
  if (counts.streams_reset - c.resets_before_window >
      options_.max_stream_resets_per_second) {
    Refuse(c, absl::StrCat("more than ", options_.max_stream_resets_per_second,
                           " stream resets in a second "
                           "(--max_stream_resets_per_second)"));
  }
}

void ConnectionGuard::Refuse(Connection& c, const std::string& why) {
  ++connections_refused_;
  LogSessionWarning("connection ", c.id, " closed: ", why);
  c.refused = true;
  c.refused_at = absl::Now();
  c.to_grpc.clear();
  // gRPC sees the connection end and cancels its calls.
  epoll_ctl(epoll_fd_, EPOLL_CTL_DEL, c.grpc, nullptr);
  close(c.grpc);
  c.grpc = -1;
  c.to_client.append(Http2GoAwayFrame(0x7fffffff, kEnhanceYourCalm, why));
}

void ConnectionGuard::Flush(Connection& c) {
  bool ok = WriteSome(c.client, &c.to_client);
  if (c.grpc >= 0) ok = WriteSome(c.grpc, &c.to_grpc) && ok;
  const bool drained = c.to_client.empty() && c.to_grpc.empty();
  if (!ok || ((c.ended || c.refused) && drained)) return Close(c.id);
  UpdateInterest(c);
}

void ConnectionGuard::UpdateInterest(Connection& c) {
  const size_t cap = options_.max_buffered_bytes;
  epoll_event client_event = Interest(0, c.id << 1);
  if (!c.ended && c.to_grpc.size() < cap) client_event.events |= EPOLLIN;
  if (!c.to_client.empty()) client_event.events |= EPOLLOUT;
  epoll_ctl(epoll_fd_, EPOLL_CTL_MOD, c.client, &client_event);
  if (c.grpc < 0) return;
  epoll_event grpc_event = Interest(0, (c.id << 1) | 1);
  if (!c.ended && c.to_client.size() < cap) grpc_event.events |= EPOLLIN;
  if (!c.to_grpc.empty()) grpc_event.events |= EPOLLOUT;
  epoll_ctl(epoll_fd_, EPOLL_CTL_MOD, c.grpc, &grpc_event);
}

std::string ConnectionGuard::PeerOf(const std::string& grpc_peer) const {
  absl::MutexLock lock(&peers_mu_);
  auto it = peers_.find(grpc_peer);
  return it == peers_.end() ? grpc_peer : it->second;
}

void ConnectionGuard::Close(uint64_t id) {
  auto it = connections_.find(id);
  if (it == connections_.end()) return;
  Connection& c = *it->second;
  {
    absl::MutexLock lock(&peers_mu_);
    peers_.erase(c.grpc_peer);
  }
  for (int fd : {c.client, c.grpc}) {
    if (fd < 0) continue;
    epoll_ctl(epoll_fd_, EPOLL_CTL_DEL, fd, nullptr);
    close(fd);
  }
  connections_.erase(it);
}

}  // namespace stylemotion::server
