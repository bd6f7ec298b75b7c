// Validation of the load tester's options: every field checked before a run,
// named in the error with the rule it broke.
#include <arpa/inet.h>
#include <netinet/in.h>

#include <algorithm>
#include <cctype>
#include <string>
#include <string_view>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "client/load_driver.h"
#include "common/config_error.h"
#include "common/status_macros.h"

namespace stylemotion::client::loadtest {
namespace {

// The load tester only connects to loopback.
constexpr char kLoopbackRule[] =
    "a loopback host:port, host in 127.0.0.0/8, localhost or [::1]";

absl::Status TargetError(std::string_view target, std::string_view why) {
  return ConfigurationError(
      "Options::server", absl::StrCat("\"", std::string(target), "\""),
      absl::StrCat(kLoopbackRule, " (", std::string(why), ")"));
}

std::string Seconds(absl::Duration d) {
  return absl::StrCat(absl::ToDoubleSeconds(d), " s");
}

}  // namespace

absl::Status ValidateLoopbackTarget(std::string_view target) {
  std::string rest(target);
  for (const char* scheme : {"dns:///", "ipv4:", "ipv6:"}) {
    if (absl::StartsWith(rest, scheme)) {
      rest = rest.substr(std::string(scheme).size());
      break;
    }
  }
  if (rest.empty()) return TargetError(target, "empty");
  if (absl::StrContains(rest, "/") || absl::StrContains(rest, ",")) {
    return TargetError(target, "not a single host:port");
  }
  std::string host;
  std::string port;
  if (rest[0] == '[') {
    const size_t close = rest.find(']');
    if (close == std::string::npos) {
      return TargetError(target, "unterminated '['");
    }
    host = rest.substr(1, close - 1);
    if (close + 1 >= rest.size() || rest[close + 1] != ':') {
      return TargetError(target, "no port after the IPv6 address");
    }
    port = rest.substr(close + 2);
    in6_addr addr = {};
    if (inet_pton(AF_INET6, host.c_str(), &addr) != 1) {
      return TargetError(target, "not an IPv6 address inside [...]");
    }
    if (!IN6_IS_ADDR_LOOPBACK(&addr)) {
      return TargetError(target, "IPv6 host is not ::1");
    }
  } else {
    const size_t colon = rest.rfind(':');
    if (colon == std::string::npos) return TargetError(target, "no port");
    host = rest.substr(0, colon);
    port = rest.substr(colon + 1);
    if (host.empty()) return TargetError(target, "no host");
    if (absl::StrContains(host, ":")) {
      return TargetError(target, "IPv6 addresses need brackets ([::1]:port)");
    }
    if (absl::AsciiStrToLower(host) != "localhost") {
      in_addr addr = {};
      if (inet_pton(AF_INET, host.c_str(), &addr) != 1) {
        return TargetError(target,
                           "host is neither localhost nor a dotted IPv4 "
                           "address");
      }
      if ((ntohl(addr.s_addr) >> 24) != 127) {
        return TargetError(target, "IPv4 host is outside 127.0.0.0/8");
      }
    }
  }
  int port_number = 0;
  if (port.empty() || !std::all_of(port.begin(), port.end(), ::isdigit) ||
      !absl::SimpleAtoi(port, &port_number) || port_number < 1 ||
      port_number > 65535) {
    return TargetError(target, "port must be a number in [1, 65535]");
  }
  return absl::OkStatus();
}

absl::Status Validate(const Options& o) {
  RETURN_IF_ERROR(ValidateLoopbackTarget(o.server));
  if (o.model_id.empty()) {
    return ConfigurationError("Options::model_id", "\"\"", "must be set");
  }
  if (o.mode != v1::INTERPOLATION_MODE_MULTI_PATH &&
      o.mode != v1::INTERPOLATION_MODE_STYLE_LABEL) {
    return ConfigurationError("Options::mode",
                              absl::StrCat(static_cast<int>(o.mode)),
                              "multipath or label");
  }
  if (o.sessions < 1 || o.sessions > kMaxSessions) {
    return ConfigurationError("Options::sessions", absl::StrCat(o.sessions),
                              absl::StrCat("in [1, ", kMaxSessions, "]"));
  }
  if (o.channels < 1 || o.channels > kMaxChannels) {
    return ConfigurationError("Options::channels", absl::StrCat(o.channels),
                              absl::StrCat("in [1, ", kMaxChannels, "]"));
  }
  if (o.characters_per_stream < 1 || o.characters_per_stream > kMaxSessions) {
    return ConfigurationError(
        "Options::characters_per_stream", absl::StrCat(o.characters_per_stream),
        absl::StrCat("in [1, ", kMaxSessions, "] (1: one session a stream)"));
  }
  if (o.characters_per_stream > 1 && o.pause_sessions) {
    return ConfigurationError(
        "Options::pause_sessions", "true",
        absl::StrCat(
            "false with characters_per_stream = ", o.characters_per_stream,
            " (a crowd's characters cannot be paused one by one)"));
  }
  if (o.duration <= absl::ZeroDuration() || o.duration > kMaxDuration) {
    return ConfigurationError(
        "Options::duration", Seconds(o.duration),
        absl::StrCat("in (0, ", Seconds(kMaxDuration), "]"));
  }
  if (o.ramp < absl::ZeroDuration() || o.ramp >= o.duration) {
    return ConfigurationError(
        "Options::ramp", Seconds(o.ramp),
        absl::StrCat("in [0, duration = ", Seconds(o.duration), ")"));
  }
  if (o.styles_per_session != 1 && o.styles_per_session != 2) {
    return ConfigurationError("Options::styles_per_session",
                              absl::StrCat(o.styles_per_session), "1 or 2");
  }
  if (o.gibbs_iterations < 0 || o.gibbs_iterations > 100000) {
    return ConfigurationError("Options::gibbs_iterations",
                              absl::StrCat(o.gibbs_iterations),
                              "in [0, 100000] (0: the model's default)");
  }
  if (o.style_interval < absl::ZeroDuration() ||
      (o.style_interval > absl::ZeroDuration() &&
       o.style_interval < absl::Milliseconds(100)) ||
      o.style_interval > kMaxDuration) {
    return ConfigurationError("Options::style_interval",
                              Seconds(o.style_interval),
                              "0 (no updates) or in [0.1 s, 600 s]");
  }
  if (o.max_transition < absl::ZeroDuration() ||
      o.max_transition > absl::Seconds(60)) {
    return ConfigurationError("Options::max_transition",
                              Seconds(o.max_transition), "in [0, 60 s]");
  }
  if (!(o.disconnect_fraction >= 0 && o.disconnect_fraction <= 1)) {
    return ConfigurationError("Options::disconnect_fraction",
                              absl::StrCat(o.disconnect_fraction), "in [0, 1]");
  }
  if (o.server_pid < 0) {
    return ConfigurationError("Options::server_pid", absl::StrCat(o.server_pid),
                              ">= 0 (0: do not measure the server)");
  }
  if (o.end_grace < absl::ZeroDuration() || o.end_grace > absl::Seconds(60)) {
    return ConfigurationError("Options::end_grace", Seconds(o.end_grace),
                              "in [0, 60 s]");
  }
  if (o.connect_timeout <= absl::ZeroDuration() ||
      o.connect_timeout > absl::Seconds(120)) {
    return ConfigurationError("Options::connect_timeout",
                              Seconds(o.connect_timeout), "in (0, 120 s]");
  }
  return absl::OkStatus();
}

absl::Status Validate(const CapacityOptions& options) {
  if (options.max_sessions_cap < 1 || options.max_sessions_cap > kMaxSessions) {
    return ConfigurationError("CapacityOptions::max_sessions_cap",
                              absl::StrCat(options.max_sessions_cap),
                              absl::StrCat("in [1, ", kMaxSessions, "]"));
  }
  if (options.max_probes < 1 || options.max_probes > 64) {
    return ConfigurationError("CapacityOptions::max_probes",
                              absl::StrCat(options.max_probes), "in [1, 64]");
  }
  if (options.confirm_failures < 0 || options.confirm_failures > 5) {
    return ConfigurationError("CapacityOptions::confirm_failures",
                              absl::StrCat(options.confirm_failures),
                              "in [0, 5]");
  }
  if (options.settle < absl::ZeroDuration() ||
      options.settle > absl::Seconds(60)) {
    return ConfigurationError("CapacityOptions::settle",
                              Seconds(options.settle), "in [0, 60 s]");
  }
  Options probe = options.base;
  probe.sessions = options.max_sessions_cap;
  probe.duration = options.probe_duration;
  absl::Status status = Validate(probe);
  if (!status.ok()) {
    return absl::Status(
        status.code(),
        absl::StrCat("capacity probe (duration = probe_duration, sessions = "
                     "max_sessions_cap): ",
                     std::string(status.message())));
  }
  return absl::OkStatus();
}

absl::Status Validate(const SweepOptions& options) {
  if (options.sessions.empty() || options.sessions.size() > 64) {
    return ConfigurationError("SweepOptions::sessions",
                              absl::StrCat(options.sessions.size(), " values"),
                              "1 to 64 values");
  }
  if (options.settle < absl::ZeroDuration() ||
      options.settle > absl::Seconds(60)) {
    return ConfigurationError("SweepOptions::settle", Seconds(options.settle),
                              "in [0, 60 s]");
  }
  for (int n : options.sessions) {
    Options probe = options.base;
    probe.sessions = n;
    probe.duration = options.probe_duration;
    absl::Status status = Validate(probe);
    if (!status.ok()) {
      return absl::Status(status.code(),
                          absl::StrCat("sweep probe (sessions = ", n,
                                       "): ", std::string(status.message())));
    }
  }
  return absl::OkStatus();
}

}  // namespace stylemotion::client::loadtest
