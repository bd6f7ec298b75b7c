#include "client/osc_packet.h"

#include <cstring>

namespace stylemotion::client {
namespace {

// `text` and its terminating NUL, padded with NULs to a multiple of 4.
void AppendPaddedString(std::string_view text, std::string* out) {
  out->append(text);
  out->append(4 - text.size() % 4, '\0');
}

void AppendBigEndian32(uint32_t value, std::string* out) {
  for (int shift = 24; shift >= 0; shift -= 8) {
    out->push_back(static_cast<char>((value >> shift) & 0xff));
  }
}

}  // namespace

OscMessage::OscMessage(std::string_view address) : address_(address) {}

OscMessage& OscMessage::Int(int32_t value) {
  tags_.push_back('i');
  AppendBigEndian32(static_cast<uint32_t>(value), &arguments_);
  return *this;
}

OscMessage& OscMessage::Float(float value) {
  tags_.push_back('f');
  uint32_t bits = 0;
  std::memcpy(&bits, &value, sizeof(bits));
  AppendBigEndian32(bits, &arguments_);
  return *this;
}

OscMessage& OscMessage::String(std::string_view value) {
  tags_.push_back('s');
  AppendPaddedString(value, &arguments_);
  return *this;
}

std::string OscMessage::Bytes() const {
  std::string out;
  AppendPaddedString(address_, &out);
  AppendPaddedString(tags_, &out);
  out += arguments_;
  return out;
}

std::string OscBundle(const std::vector<std::string>& elements,
                      uint64_t time_tag) {
  std::string out;
  AppendPaddedString("#bundle", &out);
  AppendBigEndian32(static_cast<uint32_t>(time_tag >> 32), &out);
  AppendBigEndian32(static_cast<uint32_t>(time_tag), &out);
  for (const std::string& element : elements) {
    AppendBigEndian32(static_cast<uint32_t>(element.size()), &out);
    out += element;
  }
  return out;
}

}  // namespace stylemotion::client
