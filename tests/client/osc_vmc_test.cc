// The OSC encoder against the OSC 1.0 specification's own example packets,
// and the VMC encoder's refusals. The VMC stream end to end, decoded by an
// independent receiver, is client_vmc_stream (vmc_test.sh).
#include <string>
#include <vector>

#include "client/osc_packet.h"
#include "client/vmc_encoder.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace stylemotion::client {
namespace {

using ::testing::HasSubstr;

std::string Bytes(const std::vector<int>& values) {
  std::string out;
  for (int v : values) out.push_back(static_cast<char>(v));
  return out;
}

TEST(OscMessage, EncodesTheSpecificationsFirstExample) {
  // "/oscillator/4/frequency" ,f 440.0
  EXPECT_EQ(
      OscMessage("/oscillator/4/frequency").Float(440.0f).Bytes(),
      Bytes({0x2f, 0x6f, 0x73, 0x63, 0x69, 0x6c, 0x6c, 0x61, 0x74, 0x6f, 0x72,
             0x2f, 0x34, 0x2f, 0x66, 0x72, 0x65, 0x71, 0x75, 0x65, 0x6e, 0x63,
             0x79, 0x00, 0x2c, 0x66, 0x00, 0x00, 0x43, 0xdc, 0x00, 0x00}));
}

TEST(OscMessage, EncodesTheSpecificationsSecondExample) {
  // "/foo" ,iisff 1000 -1 "hello" 1.234 5.678
  EXPECT_EQ(
      OscMessage("/foo")
          .Int(1000)
          .Int(-1)
          .String("hello")
          .Float(1.234f)
          .Float(5.678f)
          .Bytes(),
      Bytes({0x2f, 0x66, 0x6f, 0x6f, 0x00, 0x00, 0x00, 0x00, 0x2c, 0x69,
             0x69, 0x73, 0x66, 0x66, 0x00, 0x00, 0x00, 0x00, 0x03, 0xe8,
             0xff, 0xff, 0xff, 0xff, 0x68, 0x65, 0x6c, 0x6c, 0x6f, 0x00,
             0x00, 0x00, 0x3f, 0x9d, 0xf3, 0xb6, 0x40, 0xb5, 0xb2, 0x2d}));
}

TEST(OscBundle, PrefixesEachElementWithItsSize) {
  const std::string message = OscMessage("/a").Int(7).Bytes();  // 12 bytes
  const std::string bundle = OscBundle({message});
  ASSERT_EQ(bundle.size(), 8u + 8u + 4u + message.size());
  EXPECT_EQ(bundle.substr(0, 8), std::string("#bundle\0", 8));
  EXPECT_EQ(bundle.substr(8, 8), Bytes({0, 0, 0, 0, 0, 0, 0, 1}));  // now
  EXPECT_EQ(bundle.substr(16, 4), Bytes({0, 0, 0, 12}));
  EXPECT_EQ(bundle.substr(20), message);
}

TEST(VmcEncoder, NeedsUnityCoordinatesAndTheCmuJoints) {
  v1::Skeleton skeleton;
  skeleton.set_coordinates(v1::COORDINATE_SYSTEM_NATIVE);
  EXPECT_THAT(std::string(VmcEncoder::Create(skeleton).status().message()),
              HasSubstr("COORDINATE_SYSTEM_UNITY"));
  skeleton.set_coordinates(v1::COORDINATE_SYSTEM_UNITY);
  v1::Joint* root = skeleton.add_joints();
  root->set_name("root");
  root->set_parent(-1);
  const absl::Status missing = VmcEncoder::Create(skeleton).status();
  EXPECT_EQ(missing.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(missing.message()),
              HasSubstr("no joint 'lowerback' for the humanoid bone Spine"));
}

}  // namespace
}  // namespace stylemotion::client
