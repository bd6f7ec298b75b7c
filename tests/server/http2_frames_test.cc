// The connection guard's HTTP/2 reading: counts that do not depend on how the
// bytes are split, whole frames only from the splitter, and a GOAWAY laid out
// as RFC 9113 section 6.8 says (python3-h2 decodes it in
// server_hostile_clients).
#include "server/http2_frames.h"

#include <string>

#include "gtest/gtest.h"

namespace stylemotion::server {
namespace {

std::string Frame(Http2FrameType type, uint32_t stream, std::string payload) {
  std::string f;
  const uint32_t n = static_cast<uint32_t>(payload.size());
  f.push_back(static_cast<char>(n >> 16));
  f.push_back(static_cast<char>(n >> 8));
  f.push_back(static_cast<char>(n));
  f.push_back(static_cast<char>(type));
  f.push_back(0);
  for (int shift = 24; shift >= 0; shift -= 8)
    f.push_back(static_cast<char>(stream >> shift));
  return f + payload;
}

// A client's connection: preface, then HEADERS and RST_STREAM of 3 streams,
// a DATA frame and a HEADERS (trailers-like) on an old stream.
std::string ClientBytes() {
  std::string bytes(kHttp2Preface);
  for (uint32_t stream : {1u, 3u, 5u}) {
    bytes += Frame(Http2FrameType::kHeaders, stream, std::string(20, 'h'));
    bytes += Frame(Http2FrameType::kRstStream, stream, std::string(4, '\0'));
  }
  bytes += Frame(Http2FrameType::kData, 5, std::string(100, 'd'));
  bytes += Frame(Http2FrameType::kHeaders, 3, "x");
  return bytes;
}

TEST(Http2ClientReader, CountsOpensAndResetsHoweverTheBytesAreSplit) {
  const std::string bytes = ClientBytes();
  for (size_t chunk : {size_t{1}, size_t{7}, size_t{9}, bytes.size()}) {
    Http2ClientReader reader;
    for (size_t i = 0; i < bytes.size(); i += chunk) {
      reader.Feed(std::string_view(bytes).substr(i, chunk));
    }
    SCOPED_TRACE(chunk);
    EXPECT_FALSE(reader.counts().malformed);
    EXPECT_EQ(reader.counts().frames, 8);
    EXPECT_EQ(reader.counts().streams_opened, 3);
    EXPECT_EQ(reader.counts().streams_reset, 3);
  }
}

// gRPC messages in DATA frames: the 5-byte prefix announces the length, read
// before the body comes, across frames and through padding.
TEST(Http2ClientReader, ReadsTheAnnouncedMessageLengths) {
  auto prefix = [](uint32_t length) {
    std::string p(1, '\0');
    for (int shift = 24; shift >= 0; shift -= 8)
      p.push_back(static_cast<char>(length >> shift));
    return p;
  };
  std::string bytes(kHttp2Preface);
  bytes += Frame(Http2FrameType::kHeaders, 1, "h");
  // A 10-byte message and the first 3 bytes of the next prefix...
  bytes +=
      Frame(Http2FrameType::kData, 1,
            prefix(10) + std::string(10, 'm') + prefix(100 << 20).substr(0, 3));
  // ...the rest of it in a padded frame (pad length 4, 4 zero bytes).
  std::string padded(1, '\4');
  padded += prefix(100 << 20).substr(3) + std::string(4, '\0');
  std::string frame = Frame(Http2FrameType::kData, 1, padded);
  frame[4] = 0x8;  // PADDED
  bytes += frame;
  for (size_t chunk : {size_t{1}, size_t{3}, bytes.size()}) {
    Http2ClientReader reader;
    for (size_t i = 0; i < bytes.size(); i += chunk) {
      reader.Feed(std::string_view(bytes).substr(i, chunk));
    }
    SCOPED_TRACE(chunk);
    EXPECT_FALSE(reader.counts().malformed);
    EXPECT_EQ(reader.counts().largest_message_bytes, uint64_t{100} << 20);
    EXPECT_EQ(reader.counts().message_bytes_in_flight, uint64_t{100} << 20);
  }
  // Padding that does not fit in its frame is malformed.
  std::string bad(kHttp2Preface);
  std::string too_much(1, '\x09');
  too_much += "abc";
  std::string bad_frame = Frame(Http2FrameType::kData, 1, too_much);
  bad_frame[4] = 0x8;
  Http2ClientReader reader;
  reader.Feed(bad + bad_frame);
  EXPECT_TRUE(reader.counts().malformed);
}

TEST(Http2ClientReader, ANonHttp2ClientIsMalformed) {
  Http2ClientReader reader;
  reader.Feed("GET / HTTP/1.1\r\n\r\n");
  EXPECT_TRUE(reader.counts().malformed);
}

TEST(Http2FrameSplitter, GivesWholeFramesOnly) {
  const std::string a = Frame(Http2FrameType::kData, 1, "abc");
  const std::string b = Frame(Http2FrameType::kHeaders, 3, "defgh");
  Http2FrameSplitter splitter;
  splitter.Feed(a + b.substr(0, 5));
  EXPECT_EQ(splitter.Take(), a);
  EXPECT_EQ(splitter.pending_bytes(), 5u);
  splitter.Feed(b.substr(5));
  EXPECT_EQ(splitter.Take(), b);
  EXPECT_EQ(splitter.pending_bytes(), 0u);
}

TEST(Http2GoAwayFrame, IsLaidOutAsTheRfcSays) {
  const std::string f = Http2GoAwayFrame(7, 0xb, "calm");
  ASSERT_EQ(f.size(), 9u + 8u + 4u);
  EXPECT_EQ(f.substr(0, 3), std::string("\x00\x00\x0c", 3));  // length 12
  EXPECT_EQ(f[3], 0x07);                                      // GOAWAY
  EXPECT_EQ(f.substr(5, 4), std::string(4, '\0'));            // stream 0
  EXPECT_EQ(f.substr(9, 4), std::string("\x00\x00\x00\x07", 4));
  EXPECT_EQ(f.substr(13, 4), std::string("\x00\x00\x00\x0b", 4));
  EXPECT_EQ(f.substr(17), "calm");
}

}  // namespace
}  // namespace stylemotion::server
