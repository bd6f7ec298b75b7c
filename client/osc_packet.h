// OSC 1.0 packets (opensoundcontrol.org/spec-1_0), as the VMC protocol sends
// them over UDP: a message is its address pattern, its type tag string and its
// arguments, each padded with NULs to a multiple of 4 bytes, numbers
// big-endian; a bundle is "#bundle", a time tag and size-prefixed elements.
#ifndef STYLEMOTION_CLIENT_OSC_PACKET_H_
#define STYLEMOTION_CLIENT_OSC_PACKET_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace stylemotion::client {

class OscMessage {
 public:
  explicit OscMessage(std::string_view address);

  OscMessage& Int(int32_t value);
  OscMessage& Float(float value);
  OscMessage& String(std::string_view value);

  // The encoded message.
  std::string Bytes() const;

 private:
  std::string address_;
  std::string tags_ = ",";
  std::string arguments_;
};

// The OSC time tag meaning "immediately".
inline constexpr uint64_t kOscImmediately = 1;

// A bundle of encoded messages (or bundles).
std::string OscBundle(const std::vector<std::string>& elements,
                      uint64_t time_tag = kOscImmediately);

}  // namespace stylemotion::client

#endif  // STYLEMOTION_CLIENT_OSC_PACKET_H_
