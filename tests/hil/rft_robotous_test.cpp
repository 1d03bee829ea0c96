// Checks the Robotous RFT profile against hand-computed golden frames (tests/golden/
// rft_frames.log, derived from the protocol table) and its pairing/drop rules.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "exo/hil/candump_log.hpp"
#include "exo/hil/rft/robotous_rft.hpp"

namespace exo::hil::rft {
namespace {

std::vector<CandumpRecord> Golden() {
  return ReadCandumpLog(std::filesystem::path(EXO_GOLDEN_DIR) / "rft_frames.log").records;
}

TEST(RobotousRftTest, CommandsMatchGolden) {
  const auto g = Golden();
  ASSERT_EQ(g.size(), 6U);
  const RobotousRft ua({.ids = kUpperArmIds});
  EXPECT_EQ(ua.StartCommand(), g[0].frame);
  EXPECT_EQ(ua.StopCommand(), g[1].frame);
  EXPECT_EQ(ua.DecodeCommand(g[0].frame), SensorCommand::kStart);
  EXPECT_EQ(ua.DecodeCommand(g[1].frame), SensorCommand::kStop);
  EXPECT_EQ(ua.DecodeCommand(CanFrame::Classic(0xF0, {0x0B, 0, 0, 0, 0, 0, 0, 1})),
            SensorCommand::kMalformed);
  EXPECT_EQ(ua.DecodeCommand(CanFrame::Classic(0xF0, {0x0B})), SensorCommand::kMalformed);
  EXPECT_EQ(ua.DecodeCommand(CanFrame::Classic(0xF0, {0x0A, 0, 0, 0, 0, 0, 0, 0})),
            SensorCommand::kMalformed);
  EXPECT_EQ(ua.DecodeCommand(CanFrame::Classic(0xE6, {0x0B, 0, 0, 0, 0, 0, 0, 0})),
            SensorCommand::kNotForThisSensor);
}

// The identity read (0x02, read serial number) and its answer, against hand-made frames:
// 0x02, then the 15 serial bytes "EXOHIL-UA-0001" ASCII padded with 0x00 (45 58 4F 48 49 4C 2D |
// 55 41 2D 30 30 30 31 00).
TEST(RobotousRftTest, IdentityReadAndAnswerMatchGolden) {
  const auto g = ReadCandumpLog(std::filesystem::path(EXO_GOLDEN_DIR) / "rft_identity.log").records;
  ASSERT_EQ(g.size(), 3U);
  const RobotousRft ua({.ids = kUpperArmIds});
  EXPECT_EQ(ua.IdentityCommand(), g[0].frame);
  EXPECT_EQ(ua.DecodeCommand(g[0].frame), SensorCommand::kReadIdentity);
  std::array<CanFrame, 2> out;
  ASSERT_EQ(ua.EncodeIdentity("EXOHIL-UA-0001", out).frames, 2);
  EXPECT_EQ(out[0], g[1].frame);
  EXPECT_EQ(out[1], g[2].frame);
  FtDecodeState st;
  FtReading rd;
  EXPECT_EQ(ua.Decode(g[1].frame, st, rd), DecodeStatus::kPending);
  ASSERT_EQ(ua.Decode(g[2].frame, st, rd), DecodeStatus::kIdentity);
  EXPECT_EQ(std::string(st.identity.data(), st.identity_length), "EXOHIL-UA-0001");
  EXPECT_EQ(st.identities, 1U);
  EXPECT_EQ(st.readings, 0U) << "an identity is not a reading";
  // Longer than 15 characters: truncated to what the answer carries.
  ASSERT_EQ(ua.EncodeIdentity("0123456789ABCDEFGH", out).frames, 2);
  ua.Decode(out[0], st, rd);
  ASSERT_EQ(ua.Decode(out[1], st, rd), DecodeStatus::kIdentity);
  EXPECT_EQ(std::string(st.identity.data(), st.identity_length), "0123456789ABCDE");
  // A byte that is not printable ASCII: dropped as malformed, the old identity kept.
  ua.Decode(CanFrame::Classic(0xF1, {0x02, 'A', 0x07, 'B', 0, 0, 0, 0}), st, rd);
  EXPECT_EQ(ua.Decode(CanFrame::Classic(0xF2, {0, 0, 0, 0, 0, 0, 0, 0}), st, rd),
            DecodeStatus::kDropped);
  EXPECT_EQ(st.identities, 2U);
  EXPECT_EQ(std::string(st.identity.data(), st.identity_length), "0123456789ABCDE");
}

TEST(RobotousRftTest, EncodesReadingAsGolden) {
  const auto g = Golden();
  const RobotousRft ua({.ids = kUpperArmIds});
  std::array<CanFrame, 2> out;
  const EncodeResult r = ua.EncodeReading({1.0, -2.5, 49.98, 0.5, -1.25, 4.9995}, out);
  EXPECT_EQ(r.frames, 2);
  EXPECT_EQ(r.overload_mask, 0);
  EXPECT_EQ(out[0], g[2].frame);
  EXPECT_EQ(out[1], g[3].frame);
}

TEST(RobotousRftTest, SaturatesAtRangeAndSetsOverloadBits) {
  const auto g = Golden();
  const RobotousRft fa({.ids = kForearmIds});
  std::array<CanFrame, 2> out;
  const EncodeResult r = fa.EncodeReading({60.0, 0, 0, 0, 0, -7.0}, out);
  EXPECT_EQ(r.overload_mask, 0x21);
  EXPECT_EQ(out[0], g[4].frame);
  EXPECT_EQ(out[1], g[5].frame);
}

TEST(RobotousRftTest, DecodesGoldenPairWithinOneCount) {
  const auto g = Golden();
  const RobotousRft ua({.ids = kUpperArmIds});
  FtDecodeState st;
  FtReading rd;
  EXPECT_EQ(ua.Decode(g[2].frame, st, rd), DecodeStatus::kPending);
  ASSERT_EQ(ua.Decode(g[3].frame, st, rd), DecodeStatus::kReading);
  const Wrench want{1.0, -2.5, 49.98, 0.5, -1.25, 4.9995};
  for (std::size_t i = 0; i < kAxes; ++i) {
    // Exact multiples of the resolution (0.02 N, 0.0005 N m): only double rounding remains.
    EXPECT_NEAR(rd.wrench[i], want[i], 1e-12) << "axis " << i;
  }
  EXPECT_EQ(rd.overload_mask, 0);
  EXPECT_EQ(st.readings, 1U);

  const RobotousRft fa({.ids = kForearmIds});
  FtDecodeState st2;
  fa.Decode(g[4].frame, st2, rd);
  ASSERT_EQ(fa.Decode(g[5].frame, st2, rd), DecodeStatus::kReading);
  EXPECT_EQ(rd.wrench[0], 50.0);
  EXPECT_EQ(rd.wrench[5], -5.0);
  EXPECT_EQ(rd.overload_mask, 0x21);
  EXPECT_EQ(rd.status[0], 0x21);
}

TEST(RobotousRftTest, SecondFrameWithoutFirstIsCountedNotReturned) {
  const auto g = Golden();
  const RobotousRft ua({.ids = kUpperArmIds});
  FtDecodeState st;
  FtReading rd;
  rd.wrench[0] = 123.0;
  EXPECT_EQ(ua.Decode(g[3].frame, st, rd), DecodeStatus::kDropped);
  EXPECT_EQ(st.dropped_orphan, 1U);
  EXPECT_EQ(rd.wrench[0], 123.0) << "output untouched on a drop";
  EXPECT_EQ(st.readings, 0U);
}

TEST(RobotousRftTest, LoneFirstFrameIsCountedWhenTheNextFirstArrives) {
  const auto g = Golden();
  const RobotousRft ua({.ids = kUpperArmIds});
  FtDecodeState st;
  FtReading rd;
  ua.Decode(g[2].frame, st, rd);
  EXPECT_EQ(ua.Decode(g[2].frame, st, rd), DecodeStatus::kPending);
  EXPECT_EQ(st.dropped_unpaired, 1U);
  EXPECT_EQ(ua.Decode(g[3].frame, st, rd), DecodeStatus::kReading);
  EXPECT_EQ(ua.Decode(g[3].frame, st, rd), DecodeStatus::kDropped) << "second used once";
  EXPECT_EQ(st.dropped_orphan, 1U);
}

TEST(RobotousRftTest, MalformedFramesAreDropped) {
  const RobotousRft ua({.ids = kUpperArmIds});
  FtDecodeState st;
  FtReading rd;
  EXPECT_EQ(ua.Decode(CanFrame::Classic(0xF1, {0x0C, 0, 0, 0, 0, 0, 0, 0}), st, rd),
            DecodeStatus::kDropped);
  EXPECT_EQ(ua.Decode(CanFrame::Classic(0xF1, {0x0B, 0, 0}), st, rd), DecodeStatus::kDropped);
  EXPECT_EQ(st.dropped_malformed, 2U);
  ua.Decode(CanFrame::Classic(0xF1, {0x0B, 0, 0, 0, 0, 0, 0, 0}), st, rd);
  EXPECT_EQ(ua.Decode(CanFrame::Remote(0xF2, 8), st, rd), DecodeStatus::kDropped);
  EXPECT_EQ(st.dropped_malformed, 3U);
  EXPECT_EQ(st.dropped_unpaired, 1U);
  EXPECT_EQ(ua.Decode(CanFrame::Classic(0x181, {0}), st, rd), DecodeStatus::kNotForThisSensor);
}

TEST(RobotousRftTest, NanAxisIsFlaggedAndSentAsZero) {
  const RobotousRft ua({});
  std::array<CanFrame, 2> out;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const EncodeResult r = ua.EncodeReading({0, nan, 0, 0, 0, 0}, out);
  EXPECT_EQ(r.overload_mask, 0x02);
  EXPECT_EQ(out[0].data[3], 0);
  EXPECT_EQ(out[0].data[4], 0);
  EXPECT_EQ(out[1].data[6], 0x02) << "byte 14 carries wire/NaN flags";
}

TEST(RobotousRftTest, EncodeDecodeRoundTripIsWithinHalfAResolutionStep) {
  const RobotousRft hand({.ids = kHandIds});
  std::array<CanFrame, 2> out;
  FtDecodeState st;
  FtReading rd;
  for (int k = -20; k <= 20; ++k) {
    const double s = k / 20.0;
    const Wrench w{49.9 * s, -33.3 * s, 12.345 * s, 4.99 * s, -2.2222 * s, 0.0007 * s};
    ASSERT_EQ(hand.EncodeReading(w, out).overload_mask, 0);
    hand.Decode(out[0], st, rd);
    ASSERT_EQ(hand.Decode(out[1], st, rd), DecodeStatus::kReading);
    for (std::size_t i = 0; i < kAxes; ++i) {
      const double step = i < 3 ? 1.0 / 50 : 1.0 / 2000;
      EXPECT_LE(std::abs(rd.wrench[i] - w[i]), step / 2 + 1e-12) << "axis " << i << " k " << k;
    }
  }
}

TEST(RobotousRftTest, SmallOutputSpanWritesNothing) {
  const RobotousRft ua({});
  std::array<CanFrame, 1> out;
  EXPECT_EQ(ua.EncodeReading({}, out).frames, 0);
}

TEST(RobotousRftTest, ConstructorRejectsBadParameters) {
  EXPECT_THROW(RobotousRft({.ids = {0x800, 0xF1, 0xF2}}), std::invalid_argument);
  EXPECT_THROW(RobotousRft({.ids = {0xF0, 0xF0, 0xF2}}), std::invalid_argument);
  EXPECT_THROW(RobotousRft({.force_range_n = 0.0}), std::invalid_argument);
  EXPECT_THROW(RobotousRft({.torque_range_nm = 20.0}), std::invalid_argument);
  try {
    RobotousRft({.ids = {0x800, 0xF1, 0xF2}});
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("0x800"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace exo::hil::rft
