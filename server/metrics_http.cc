#include "server/metrics_http.h"

#include <httplib.h>
#include <sys/socket.h>

#include <chrono>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace stylemotion::server {
namespace {

constexpr int kMetricsWorkers = 64;
constexpr int kMetricsSocketTimeoutSeconds = 2;

}  // namespace

MetricsHttpServer::MetricsHttpServer()
    : http_(std::make_unique<httplib::Server>()) {}

absl::StatusOr<std::unique_ptr<MetricsHttpServer>> MetricsHttpServer::Start(
    const std::string& address, std::function<std::string()> body,
    std::function<bool(const std::string& authorization)> authorize) {
  const size_t colon = address.rfind(':');
  int port = -1;
  if (colon == std::string::npos || colon == 0 ||
      !absl::SimpleAtoi(address.substr(colon + 1), &port) || port < 0 ||
      port > 65535) {
    return absl::InvalidArgumentError(
        absl::StrCat("--metrics_address = '", address, "' is not host:port"));
  }
  const std::string host = address.substr(0, colon);
  std::unique_ptr<MetricsHttpServer> server(new MetricsHttpServer());
  // httplib's default also sets SO_REUSEPORT, with which a second server on
  // the same port would bind too and answer half the scrapes. SO_REUSEADDR
  // alone still allows a restart while old connections are in TIME_WAIT.
  server->http_->set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
  // Sockets that connect and send nothing (or half a request) hold a worker
  // each for at most the timeouts; with 64 workers a scrape still gets one
  // at once while up to 63 such sockets dangle (server_hostile_clients).
  server->http_->new_task_queue = [] {
    return new httplib::ThreadPool(kMetricsWorkers);
  };
  server->http_->set_read_timeout(kMetricsSocketTimeoutSeconds);
  server->http_->set_write_timeout(kMetricsSocketTimeoutSeconds);
  server->http_->set_keep_alive_timeout(kMetricsSocketTimeoutSeconds);
  server->http_->Get("/metrics", [body = std::move(body),
                                  authorize = std::move(authorize)](
                                     const httplib::Request& request,
                                     httplib::Response& response) {
    if (authorize && !authorize(request.get_header_value("Authorization"))) {
      response.status = 401;
      response.set_content("a bearer token of --auth_tokens_file is needed\n",
                           "text/plain");
      return;
    }
    response.set_content(body(), "text/plain; version=0.0.4; charset=utf-8");
  });
  server->port_ = port == 0
                      ? server->http_->bind_to_any_port(host)
                      : (server->http_->bind_to_port(host, port) ? port : -1);
  if (server->port_ <= 0) {
    return absl::UnavailableError(
        absl::StrCat("cannot listen on --metrics_address = ", address));
  }
  MetricsHttpServer* self = server.get();
  server->thread_ = std::thread([self] {
    self->http_->listen_after_bind();
    self->listen_returned_ = true;
  });
  return server;
}

MetricsHttpServer::~MetricsHttpServer() {
  // A listener that never bound has no thread to stop (Start failed).
  if (!thread_.joinable()) return;
  // stop() only acts on a running listener: wait until the thread is in it.
  while (!http_->is_running() && !listen_returned_) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  http_->stop();
  if (thread_.joinable()) thread_.join();
}

}  // namespace stylemotion::server
