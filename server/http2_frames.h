// Just enough HTTP/2 (RFC 9113) framing for the connection guard
// (connection_guard.h): finding frame boundaries in a byte stream and counting
// the frames that open and reset streams, without decoding headers or data.
#ifndef STYLEMOTION_SERVER_HTTP2_FRAMES_H_
#define STYLEMOTION_SERVER_HTTP2_FRAMES_H_

#include <cstddef>
#include <cstdint>
#include <map>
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
  // The largest gRPC message announced so far: the length in the 5-byte
  // prefix of each message in DATA frames, read as soon as the prefix has
  // come, before the message itself.
  uint64_t largest_message_bytes = 0;
  // Bytes of messages announced and not received yet, over all streams.
  uint64_t message_bytes_in_flight = 0;
  // Not HTTP/2 (no preface, a frame too large, bad padding), or more streams
  // with a message half sent than kMaxStreamsInFlight.
  bool malformed = false;
};

// Reads a client's side of a connection incrementally: Feed() any split of
// the bytes and the counts are the same.
class Http2ClientReader {
 public:
  // Frames larger than this (the default SETTINGS_MAX_FRAME_SIZE is 16 KiB;
  // gRPC's server allows up to 16 MiB) make the stream malformed.
  static constexpr uint32_t kMaxFrameBytes = 16 << 20;
  static constexpr size_t kMaxStreamsInFlight = 4096;

  void Feed(std::string_view bytes);
  const Http2ClientCounts& counts() const { return counts_; }

 private:
  // Where a stream is in its gRPC messages: in a 5-byte prefix, or in a
  // message's body.
  struct MessageCursor {
    unsigned char prefix[5] = {};
    size_t prefix_seen = 0;
    uint64_t body_left = 0;
  };
  void StartFrame();
  // A stream that ended or was reset: its unfinished message is not coming.
  void Forget(uint32_t stream);
  // A DATA frame's payload bytes (padding handled here).
  void ConsumeData(std::string_view bytes);
  void ConsumeMessages(MessageCursor& cursor, std::string_view bytes);

  size_t preface_seen_ = 0;
  char header_[kHttp2FrameHeaderBytes] = {};
  size_t header_seen_ = 0;
  uint64_t payload_left_ = 0;
  // The DATA frame being read: its stream, whether its pad length byte is
  // still to come, and how many padding bytes end it.
  bool in_data_ = false;
  uint32_t data_stream_ = 0;
  bool awaiting_pad_length_ = false;
  uint64_t padding_left_ = 0;
  bool end_stream_ = false;
  uint32_t highest_stream_ = 0;
  std::map<uint32_t, MessageCursor> cursors_;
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
