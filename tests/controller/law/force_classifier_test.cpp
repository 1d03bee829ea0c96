// The classification table of the seed paper, entry by entry.

#include "exo/controller/law/force_classifier.hpp"

#include <gtest/gtest.h>

#include "law_test_util.hpp"

namespace exo::controller {
namespace {

/// The wrench with only the listed axes kept.
Wrench Only(const Wrench& w, std::initializer_list<int> axes) {
  Wrench out = Wrench::Zero();
  for (const int a : axes) out(a) = w(a);
  return out;
}

TEST(ForceClassifierTest, SplitsEachCuffAsThePapersTable) {
  const std::array<Wrench, kCuffs> w = {test::DistinctWrench(1.0), test::DistinctWrench(2.0),
                                        test::DistinctWrench(3.0)};
  ClassifiedForces out;
  ForceClassifier(1.0).Classify(w, out);
  // Exact: the classifier copies or zeroes values, nothing is computed.
  // UA: MC Fy Fz, AC Ty Tz, CC uncoupled Fx, no coupled CC, RC Tx.
  const CuffComponents& ua = out.cuff[0];
  EXPECT_EQ(ua.major, Only(w[0], {kFy, kFz}));
  EXPECT_EQ(ua.assistant, Only(w[0], {kTy, kTz}));
  EXPECT_EQ(ua.coordination_uncoupled, Only(w[0], {kFx}));
  EXPECT_EQ(ua.coordination_coupled, Wrench::Zero());
  EXPECT_EQ(ua.redundant, Only(w[0], {kTx}));
  // FA: MC Fy Fz, AC Ty Tz, CC uncoupled Fx, coupled Fy Fz, RC Tx.
  const CuffComponents& fa = out.cuff[1];
  EXPECT_EQ(fa.major, Only(w[1], {kFy, kFz}));
  EXPECT_EQ(fa.assistant, Only(w[1], {kTy, kTz}));
  EXPECT_EQ(fa.coordination_uncoupled, Only(w[1], {kFx}));
  EXPECT_EQ(fa.coordination_coupled, Only(w[1], {kFy, kFz}));
  EXPECT_EQ(fa.redundant, Only(w[1], {kTx}));
  // HA: MC Tx Fy Fz, AC Ty Tz, CC uncoupled Fx, coupled Fy Fz, no RC.
  const CuffComponents& ha = out.cuff[2];
  EXPECT_EQ(ha.major, Only(w[2], {kTx, kFy, kFz}));
  EXPECT_EQ(ha.assistant, Only(w[2], {kTy, kTz}));
  EXPECT_EQ(ha.coordination_uncoupled, Only(w[2], {kFx}));
  EXPECT_EQ(ha.coordination_coupled, Only(w[2], {kFy, kFz}));
  EXPECT_EQ(ha.redundant, Wrench::Zero());
}

TEST(ForceClassifierTest, EveryAxisOfEveryCuffHasAClass) {
  // MC, AC, uncoupled CC and RC partition the six axes at each cuff (the coupled CC repeat MC).
  for (std::size_t c = 0; c < kCuffs; ++c) {
    const ClassMasks& m = kClassTable[c];
    EXPECT_EQ(m.major | m.assistant | m.coordination_uncoupled | m.redundant, 0b111111) << c;
    EXPECT_EQ(m.major & m.assistant, 0) << c;
    EXPECT_EQ((m.major | m.assistant) & (m.coordination_uncoupled | m.redundant), 0) << c;
    EXPECT_EQ(m.coordination_coupled & ~m.major, 0) << c;
  }
}

TEST(ForceClassifierTest, AttenuatesTheRedundantComponentsByTheFactor) {
  const std::array<Wrench, kCuffs> w = {test::DistinctWrench(1.0), test::DistinctWrench(2.0),
                                        test::DistinctWrench(3.0)};
  ClassifiedForces out;
  ForceClassifier(0.25).Classify(w, out);
  EXPECT_EQ(out.cuff[0].redundant(kTx), 0.25 * w[0](kTx));  // exact: one multiplication
  EXPECT_EQ(out.cuff[1].redundant(kTx), 0.25 * w[1](kTx));
  ForceClassifier(0.0).Classify(w, out);
  EXPECT_EQ(out.cuff[0].redundant, Wrench::Zero());
  EXPECT_EQ(out.cuff[1].redundant, Wrench::Zero());
}

}  // namespace
}  // namespace exo::controller
