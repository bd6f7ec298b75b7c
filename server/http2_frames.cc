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
      if (in_data_) ConsumeData(bytes.substr(0, n));
      payload_left_ -= n;
      bytes.remove_prefix(n);
      if (payload_left_ == 0 && in_data_ && end_stream_) {
        Forget(data_stream_);
      }
      continue;
    }
    const size_t n =
        std::min(bytes.size(), kHttp2FrameHeaderBytes - header_seen_);
    std::copy_n(bytes.data(), n, header_ + header_seen_);
    header_seen_ += n;
    bytes.remove_prefix(n);
    if (header_seen_ < kHttp2FrameHeaderBytes) return;
    header_seen_ = 0;
    StartFrame();
  }
}

void Http2ClientReader::StartFrame() {
  const uint32_t length = Read24(header_);
  const auto type = static_cast<Http2FrameType>(header_[3]);
  const auto flags = static_cast<unsigned char>(header_[4]);
  const uint32_t stream = Read31(header_ + 5);
  if (length > kMaxFrameBytes) {
    counts_.malformed = true;
    return;
  }
  ++counts_.frames;
  constexpr unsigned char kEndStream = 0x1, kPadded = 0x8;
  in_data_ = type == Http2FrameType::kData;
  if (in_data_) {
    data_stream_ = stream;
    awaiting_pad_length_ = (flags & kPadded) != 0;
    padding_left_ = 0;
    end_stream_ = (flags & kEndStream) != 0;
    if (cursors_.size() >= kMaxStreamsInFlight && cursors_.count(stream) == 0) {
      counts_.malformed = true;
      return;
    }
    if (length == 0 && end_stream_) Forget(stream);
  } else if (type == Http2FrameType::kHeaders && stream > highest_stream_) {
    highest_stream_ = stream;
    ++counts_.streams_opened;
  } else if (type == Http2FrameType::kRstStream) {
    ++counts_.streams_reset;
    Forget(stream);
  }
  payload_left_ = length;
}

void Http2ClientReader::Forget(uint32_t stream) {
  auto it = cursors_.find(stream);
  if (it == cursors_.end()) return;
  counts_.message_bytes_in_flight -= it->second.body_left;
  cursors_.erase(it);
}

void Http2ClientReader::ConsumeData(std::string_view bytes) {
  uint64_t frame_left = payload_left_;  // the frame's bytes from bytes[0] on
  if (awaiting_pad_length_ && !bytes.empty()) {
    awaiting_pad_length_ = false;
    padding_left_ = static_cast<unsigned char>(bytes[0]);
    bytes.remove_prefix(1);
    --frame_left;
    if (padding_left_ > frame_left) {  // the padding must fit in the frame
      counts_.malformed = true;
      return;
    }
  }
  // The padding ends the frame; the bytes before it are data.
  const uint64_t data_left =
      frame_left > padding_left_ ? frame_left - padding_left_ : 0;
  const size_t data =
      static_cast<size_t>(std::min<uint64_t>(bytes.size(), data_left));
  ConsumeMessages(cursors_[data_stream_], bytes.substr(0, data));
}

void Http2ClientReader::ConsumeMessages(MessageCursor& cursor,
                                        std::string_view bytes) {
  while (!bytes.empty()) {
    if (cursor.body_left > 0) {
      const size_t n = static_cast<size_t>(
          std::min<uint64_t>(bytes.size(), cursor.body_left));
      cursor.body_left -= n;
      counts_.message_bytes_in_flight -= n;
      bytes.remove_prefix(n);
      continue;
    }
    cursor.prefix[cursor.prefix_seen++] = static_cast<unsigned char>(bytes[0]);
    bytes.remove_prefix(1);
    if (cursor.prefix_seen < 5) continue;
    cursor.prefix_seen = 0;
    cursor.body_left = (uint64_t{cursor.prefix[1]} << 24) |
                       (uint64_t{cursor.prefix[2]} << 16) |
                       (uint64_t{cursor.prefix[3]} << 8) | cursor.prefix[4];
    counts_.largest_message_bytes =
        std::max(counts_.largest_message_bytes, cursor.body_left);
    counts_.message_bytes_in_flight += cursor.body_left;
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
