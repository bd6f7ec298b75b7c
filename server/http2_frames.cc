#include "server/http2_frames.h"

#include <algorithm>

namespace stylemotion::server {
namespace {

uint32_t Read24(const char* p) {
  const auto* u = reinterpret_cast<const unsigned char*>(p);
  return (uint32_t{u[0]} << 16) | (uint32_t{u[1]} << 8) | u[2];
}

uint32_t Read31(const char* p) {
  const auto* u = reinterpret_cast<const unsigned char*>(p);
  return ((uint32_t{u[0]} & 0x7f) << 24) | (uint32_t{u[1]} << 16) |
         (uint32_t{u[2]} << 8) | u[3];
}

void Append32(std::string* out, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) {
    out->push_back(static_cast<char>((v >> shift) & 0xff));
  }
}

}  // namespace

void Http2ClientReader::Feed(std::string_view bytes) {
  while (!bytes.empty() && !counts_.malformed) {
    if (preface_seen_ < kHttp2Preface.size()) {
      const size_t n =
          std::min(bytes.size(), kHttp2Preface.size() - preface_seen_);
      if (bytes.substr(0, n) != kHttp2Preface.substr(preface_seen_, n)) {
        counts_.malformed = true;
        return;
      }
      preface_seen_ += n;
      bytes.remove_prefix(n);
      continue;
    }
    if (payload_left_ > 0) {
      const size_t n =
          static_cast<size_t>(std::min<uint64_t>(bytes.size(), payload_left_));
      payload_left_ -= n;
      bytes.remove_prefix(n);
      continue;
    }
    const size_t n =
        std::min(bytes.size(), kHttp2FrameHeaderBytes - header_seen_);
    std::copy_n(bytes.data(), n, header_ + header_seen_);
    header_seen_ += n;
    bytes.remove_prefix(n);
    if (header_seen_ < kHttp2FrameHeaderBytes) return;
    header_seen_ = 0;
    const uint32_t length = Read24(header_);
    const auto type = static_cast<Http2FrameType>(header_[3]);
    const uint32_t stream = Read31(header_ + 5);
    if (length > kMaxFrameBytes) {
      counts_.malformed = true;
      return;
    }
    ++counts_.frames;
    if (type == Http2FrameType::kHeaders && stream > highest_stream_) {
      highest_stream_ = stream;
      ++counts_.streams_opened;
    } else if (type == Http2FrameType::kRstStream) {
      ++counts_.streams_reset;
    }
    payload_left_ = length;
  }
}

std::string Http2FrameSplitter::Take() {
  size_t end = 0;
  while (pending_.size() - end >= kHttp2FrameHeaderBytes) {
    const size_t frame = kHttp2FrameHeaderBytes + Read24(pending_.data() + end);
    if (pending_.size() - end < frame) break;
    end += frame;
  }
  std::string whole = pending_.substr(0, end);
  pending_.erase(0, end);
  return whole;
}

std::string Http2GoAwayFrame(uint32_t last_stream_id, uint32_t error_code,
                             std::string_view debug) {
  std::string frame;
  const uint32_t length = 8 + static_cast<uint32_t>(debug.size());
  frame.push_back(static_cast<char>((length >> 16) & 0xff));
  frame.push_back(static_cast<char>((length >> 8) & 0xff));
  frame.push_back(static_cast<char>(length & 0xff));
  frame.push_back(static_cast<char>(Http2FrameType::kGoAway));
  frame.push_back(0);   // flags
  Append32(&frame, 0);  // stream 0
  Append32(&frame, last_stream_id & 0x7fffffff);
  Append32(&frame, error_code);
  frame.append(debug);
  return frame;
}

}  // namespace stylemotion::server
