// Just enough HTTP/2 (RFC 9113) framing for the connection guard
// (connection_guard.h): finding frame boundaries in a byte stream and counting
// the frames that open and reset streams, without decoding headers or data.
#ifndef STYLEMOTION_SERVER_HTTP2_FRAMES_H_
#define STYLEMOTION_SERVER_HTTP2_FRAMES_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace stylemotion::server {

inline constexpr std::string_view kHttp2Preface =
    "PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n";
inline constexpr size_t kHttp2FrameHeaderBytes = 9;

enum class Http2FrameType : uint8_t {
  kData = 0x0,
  kHeaders = 0x1,
  kRstStream = 0x3,
  kGoAway = 0x7,
};

// What a client's bytes held so far.
struct Http2ClientCounts {
  int64_t frames = 0;
  int64_t streams_opened = 0;  // HEADERS on a stream id above every earlier
  int64_t streams_reset = 0;   // RST_STREAM frames
  bool malformed = false;      // not HTTP/2: no preface, a frame too large
};

// Reads a client's side of a connection incrementally: Feed() any split of
// the bytes and the counts are the same.
class Http2ClientReader {
 public:
  // Frames larger than this (the default SETTINGS_MAX_FRAME_SIZE is 16 KiB;
  // gRPC's server allows up to 16 MiB) make the stream malformed.
  static constexpr uint32_t kMaxFrameBytes = 16 << 20;

  void Feed(std::string_view bytes);
  const Http2ClientCounts& counts() const { return counts_; }

 private:
  size_t preface_seen_ = 0;
  char header_[kHttp2FrameHeaderBytes] = {};
  size_t header_seen_ = 0;
  uint64_t payload_left_ = 0;
  uint32_t highest_stream_ = 0;
  Http2ClientCounts counts_;
};

// Splits a byte stream into whole frames (the server's side, which starts
// with a frame, not a preface): Take() returns the longest prefix of the
// bytes fed so far that ends at a frame boundary and keeps the rest.
class Http2FrameSplitter {
 public:
  void Feed(std::string_view bytes) { pending_.append(bytes); }
  // The whole frames fed so far, removed from the pending bytes.
  std::string Take();
  size_t pending_bytes() const { return pending_.size(); }

 private:
  std::string pending_;
};

// A GOAWAY frame (stream 0) with `last_stream_id`, `error_code` (0xb:
// ENHANCE_YOUR_CALM) and `debug` text.
std::string Http2GoAwayFrame(uint32_t last_stream_id, uint32_t error_code,
                             std::string_view debug);

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_HTTP2_FRAMES_H_
