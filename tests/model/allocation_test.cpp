// The real-time calls (kinematics, Jacobians, dynamics) allocate nothing once the model is
// built: the shared allocation counter (tests/testing) replaces global operator new in this test
// binary, and a test compares the count before and after the calls.

#include <gtest/gtest.h>

#include <new>
#include <vector>

#include "allocation_counter.hpp"
#include "exo/model/dynamics.hpp"
#include "exo/model/kinematics.hpp"
#include "model_test_util.hpp"

namespace exo::model {
namespace {

using test::Model9;
using test::Vector9;

TEST(AllocationTest, CounterSeesAnAllocation) {
  // The counter itself works (otherwise the next test could not fail).
  const long before = exo::test::AllocationCount();
  {
    const std::vector<int> v(3, 1);
    const long after = exo::test::AllocationCount();
    EXPECT_EQ(v.size(), 3U);
    EXPECT_EQ(after - before, 1);
  }
}

TEST(AllocationTest, CounterSeesANothrowAllocationAndFreesItsMemory) {
  // The nothrow forms are replaced too (std::stable_partition's temporary buffer uses them):
  // under AddressSanitizer a form left out is ASan's, and our delete of it is a mismatch.
  const long before = exo::test::AllocationCount();
  int* p = new (std::nothrow) int(7);
  const long after = exo::test::AllocationCount();
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(*p, 7);
  EXPECT_EQ(after - before, 1);
  delete p;
  int* a = new (std::nothrow) int[3]{};
  EXPECT_EQ(exo::test::AllocationCount() - after, 1);
  delete[] a;
}

TEST(AllocationTest, RealTimeModelCallsDoNotAllocate) {
  const Model9& exo = test::Exoskeleton();
  const int ua = exo.FrameIndex("ft_ua");
  const int ha = exo.FrameIndex("ft_ha");
  const JointRange bas_ua = exo.Range("SC2", "SH2");
  test::RandomStates random(61);
  Vector9 q[8], v[8], a[8];
  for (int k = 0; k < 8; ++k) {
    q[k] = random.Positions(exo);
    v[k] = random.Symmetric(9.3);
    a[k] = random.Symmetric(50.0);
  }
  Data<9> data;
  Eigen::Matrix<double, 6, 3> j3;
  Model9::Jacobian j9;
  Eigen::Isometry3d pose;
  double sink = 0.0;
  const long before = exo::test::AllocationCount();
  for (int k = 0; k < 8; ++k) {
    ComputeDynamics(exo, data, q[k], v[k]);
    sink += static_cast<double>(FrameJacobian(exo, data, ua, bas_ua, ReferenceFrame::kLocal, j3));
    sink += static_cast<double>(
        FrameJacobian(exo, data, ha, JointRange{0, 9}, ReferenceFrame::kWorldAligned, j9));
    sink += static_cast<double>(FramePlacement(exo, data, ha, pose));
    sink += Rnea(exo, data, q[k], v[k], a[k])(0);
    sink += MassMatrix(exo, data, q[k])(0, 0);
    sink += Gravity(exo, data, q[k])(1);
    sink += Coriolis(exo, data, q[k], v[k])(2);
    sink += ForwardDynamics(exo, data, q[k], v[k], a[k])(3);
  }
  EXPECT_EQ(exo::test::AllocationCount() - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace exo::model
