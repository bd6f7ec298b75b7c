// A small HTTP listener for GET /metrics (cpp-httplib, Debian's
// libcpp-httplib-dev), on its own thread beside the gRPC server. Every other
// path is 404. Scrapes call `body` on the listener's thread.
#ifndef STYLEMOTION_SERVER_METRICS_HTTP_H_
#define STYLEMOTION_SERVER_METRICS_HTTP_H_

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "absl/status/statusor.h"

namespace httplib {
class Server;
}

namespace stylemotion::server {

class MetricsHttpServer {
 public:
  // `address` is host:port; port 0 picks a free one. UNAVAILABLE when it
  // cannot be bound, INVALID_ARGUMENT when it is not host:port.
  // With `authorize`, a scrape whose Authorization header it refuses gets
  // 401.
  static absl::StatusOr<std::unique_ptr<MetricsHttpServer>> Start(
      const std::string& address, std::function<std::string()> body,
      std::function<bool(const std::string& authorization)> authorize =
          nullptr);
  ~MetricsHttpServer();  // stops listening and joins the thread

  int port() const { return port_; }

 private:
  MetricsHttpServer();

  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
  std::atomic<bool> listen_returned_{false};
  int port_ = 0;
};

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_METRICS_HTTP_H_
