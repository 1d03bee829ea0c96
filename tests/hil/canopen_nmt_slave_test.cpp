// NmtSlave alone: which NMT frames reach the node, where each command leads, the boot-up and
// the services each state serves (CiA 301 7.3.2.2).
#include <gtest/gtest.h>

#include "canopen_test_util.hpp"
#include "exo/hil/canopen/nmt.hpp"
#include "exo/hil/canopen/nmt_slave.hpp"

namespace exo::hil::canopen {
namespace {

using testing_util::Frame;

TEST(NmtSlaveTest, AcceptsCommandsForItsIdAndForAllNodes) {
  NmtSlave nmt(3);
  EXPECT_EQ(nmt.Accept(Frame("000#0103")), NmtCommand::kStart);
  EXPECT_EQ(nmt.Accept(Frame("000#0200")), NmtCommand::kStop);
  EXPECT_EQ(nmt.Accept(NmtFrame(NmtCommand::kResetCommunication, 3)),
            NmtCommand::kResetCommunication);
  EXPECT_EQ(nmt.GetStats().commands, 3U);
  EXPECT_EQ(nmt.GetStats().dropped, 0U);
}

TEST(NmtSlaveTest, IgnoresCommandsForOtherNodesWithoutCountingThem) {
  NmtSlave nmt(3);
  EXPECT_FALSE(nmt.Accept(Frame("000#0104")).has_value());
  EXPECT_FALSE(nmt.Accept(Frame("000#817F")).has_value());
  EXPECT_EQ(nmt.GetStats().commands, 0U);
  EXPECT_EQ(nmt.GetStats().dropped, 0U);
}

TEST(NmtSlaveTest, DropsAndCountsMalformedFrames) {
  NmtSlave nmt(3);
  EXPECT_FALSE(nmt.Accept(Frame("000#01")).has_value());      // DLC 1
  EXPECT_FALSE(nmt.Accept(Frame("000#010300")).has_value());  // DLC 3
  EXPECT_FALSE(nmt.Accept(Frame("000#0703")).has_value());    // unknown command specifier
  EXPECT_FALSE(nmt.Accept(Frame("000#R")).has_value());       // remote frame
  EXPECT_EQ(nmt.GetStats().dropped, 4U);
  EXPECT_EQ(nmt.GetStats().commands, 0U);
}

TEST(NmtSlaveTest, EachCommandLeadsToItsState) {
  EXPECT_EQ(NmtSlave::TargetState(NmtCommand::kStart), NmtState::kOperational);
  EXPECT_EQ(NmtSlave::TargetState(NmtCommand::kStop), NmtState::kStopped);
  EXPECT_EQ(NmtSlave::TargetState(NmtCommand::kEnterPreOperational), NmtState::kPreOperational);
  EXPECT_EQ(NmtSlave::TargetState(NmtCommand::kResetNode), NmtState::kPreOperational);
  EXPECT_EQ(NmtSlave::TargetState(NmtCommand::kResetCommunication), NmtState::kPreOperational);
}

TEST(NmtSlaveTest, BootUpGoesFromInitialisingToPreOperational) {
  NmtSlave nmt(3);
  EXPECT_FALSE(nmt.PoweredOn());
  EXPECT_EQ(nmt.State(), NmtState::kInitialising);
  nmt.BeginInitialisation();
  EXPECT_TRUE(nmt.PoweredOn());
  EXPECT_EQ(nmt.State(), NmtState::kInitialising);
  nmt.CompleteBootUp();
  EXPECT_EQ(nmt.State(), NmtState::kPreOperational);
  EXPECT_EQ(nmt.Enter(NmtState::kOperational), NmtState::kPreOperational);
  EXPECT_EQ(nmt.State(), NmtState::kOperational);
  nmt.BeginInitialisation();  // a reset
  EXPECT_EQ(nmt.State(), NmtState::kInitialising);
  EXPECT_TRUE(nmt.PoweredOn());
}

TEST(NmtSlaveTest, ServesSdoSyncEmcyInPreOperationalAndOperationalAndPdosOnlyInOperational) {
  NmtSlave nmt(3);
  nmt.BeginInitialisation();
  EXPECT_FALSE(nmt.ServesSdoSyncEmcy());
  EXPECT_FALSE(nmt.ServesPdo());
  nmt.CompleteBootUp();
  EXPECT_TRUE(nmt.ServesSdoSyncEmcy());
  EXPECT_FALSE(nmt.ServesPdo());
  nmt.Enter(NmtState::kOperational);
  EXPECT_TRUE(nmt.ServesSdoSyncEmcy());
  EXPECT_TRUE(nmt.ServesPdo());
  nmt.Enter(NmtState::kStopped);
  EXPECT_FALSE(nmt.ServesSdoSyncEmcy());
  EXPECT_FALSE(nmt.ServesPdo());
}

}  // namespace
}  // namespace exo::hil::canopen
