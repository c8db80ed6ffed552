// The status byte's MAV (bit 4: a reply is queued) and MSS/RQS (bit 6: the service request,
// per the *SRE mask) as a client of vmst serve sees them through the instrument channel.
#include <gtest/gtest.h>

#include <string>

#include "serve_fixture.h"

namespace vmst::instrument {
namespace {

using testing::ServedModel;

int status_byte_at_end(const std::string& reply) {
  return std::stoi(reply.substr(reply.rfind(';') == std::string::npos ? 0 : reply.rfind(';') + 1));
}

TEST(ServeStatusByte, MavIsSetWhileAReplyIsQueuedAndClearedOnceItIsSent) {
  ServedModel m("mav");
  m.send("*CLS");
  EXPECT_EQ(std::stoi(m.send("*STB?")) & serve::stb::kMessageAvailable, 0);  // nothing queued before it
  EXPECT_EQ(status_byte_at_end(m.send("MEAS:FORC?;*STB?")) & serve::stb::kMessageAvailable,
            serve::stb::kMessageAvailable);
  EXPECT_EQ(status_byte_at_end(m.send("*IDN?;*STB?")) & serve::stb::kMessageAvailable,
            serve::stb::kMessageAvailable);
  // The reply was sent with its message: the next message starts without MAV.
  EXPECT_EQ(std::stoi(m.send("*STB?")) & serve::stb::kMessageAvailable, 0);
  // A setting before *STB? queues nothing.
  EXPECT_EQ(std::stoi(m.send("*ESE 0;*STB?")) & serve::stb::kMessageAvailable, 0);
  EXPECT_EQ(m.error(), 0);
}

TEST(ServeStatusByte, TheServiceRequestBitFollowsTheSreMask) {
  ServedModel m("srq");
  m.send("*CLS;*SRE 0");
  EXPECT_EQ(status_byte_at_end(m.send("MEAS:FORC?;*STB?")) & serve::stb::kMasterSummary, 0);  // MAV, not enabled
  m.send("*SRE 16");
  EXPECT_EQ(status_byte_at_end(m.send("MEAS:FORC?;*STB?")),
            serve::stb::kMessageAvailable | serve::stb::kMasterSummary);
  EXPECT_EQ(std::stoi(m.send("*STB?")), 0);  // no reply queued: no request
  // An error in the queue (bit 2) requests service when *SRE enables bit 2, not otherwise.
  m.send("LOAD:FROB 1");
  EXPECT_EQ(std::stoi(m.send("*STB?")), serve::stb::kErrorQueue);
  m.send("*SRE 4");
  EXPECT_EQ(std::stoi(m.send("*STB?")), serve::stb::kErrorQueue | serve::stb::kMasterSummary);
  EXPECT_EQ(std::stoi(m.send("*SRE?")), 4);
  EXPECT_EQ(m.error(), serve::error_code::kUndefinedHeader);
  EXPECT_EQ(std::stoi(m.send("*STB?")), 0);
}

}  // namespace
}  // namespace vmst::instrument
