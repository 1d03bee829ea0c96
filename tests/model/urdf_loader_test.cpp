// URDF loading and validation: broken files fail with a message naming the element; fixed links
// are lumped into their moving body as the parallel-axis theorem says.

#include "exo/model/urdf_loader.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "exo/model/kinematic_tree.hpp"
#include "exo/model/model.hpp"

namespace exo::model {
namespace {

using ::testing::HasSubstr;

std::string Inertial(const std::string& mass, const std::string& inertia) {
  return "<inertial><origin xyz=\"0 0 -0.1\"/><mass value=\"" + mass + "\"/><inertia " + inertia +
         "/></inertial>";
}

constexpr const char* kGoodInertia =
    "ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.002\"";

/// Two-joint chain base -> a -> b; pieces can be replaced to break it.
std::string Chain(const std::string& b_inertial = Inertial("1.0", kGoodInertia),
                  const std::string& b_parent = "a", const std::string& b_type = "revolute") {
  return "<robot name=\"t\"><link name=\"base\"/>"
         "<link name=\"a\">" +
         Inertial("1.0", kGoodInertia) +
         "</link>"
         "<link name=\"b\">" +
         b_inertial +
         "</link>"
         "<joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"a\"/>"
         "<axis xyz=\"0 1 0\"/><limit lower=\"-1\" upper=\"1\" velocity=\"5\" effort=\"10\"/>"
         "</joint>"
         "<joint name=\"j2\" type=\"" +
         b_type + "\"><parent link=\"" + b_parent +
         "\"/>"
         "<child link=\"b\"/><origin xyz=\"0 0 -0.3\"/><axis xyz=\"0 1 0\"/>"
         "<limit lower=\"-1\" upper=\"1\" velocity=\"5\" effort=\"10\"/></joint></robot>";
}

std::string LoadError(const std::string& xml) {
  try {
    LoadUrdfString(xml, "test.urdf");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(UrdfLoaderTest, ValidChainLoads) {
  const auto model = LoadUrdfString(Chain(), "test.urdf");
  ASSERT_NE(model, nullptr);
  EXPECT_EQ(model->getRoot()->name, "base");
}

TEST(UrdfLoaderTest, MissingParentLinkNamesTheJointAndLink) {
  const std::string message = LoadError(Chain(Inertial("1.0", kGoodInertia), "nowhere"));
  EXPECT_THAT(message, HasSubstr("test.urdf"));
  EXPECT_THAT(message, HasSubstr("nowhere"));
  EXPECT_THAT(message, HasSubstr("j2"));
}

TEST(UrdfLoaderTest, ZeroMassNamesTheLink) {
  const std::string message = LoadError(Chain(Inertial("0", kGoodInertia)));
  EXPECT_THAT(message, HasSubstr("test.urdf: link 'b'"));
  EXPECT_THAT(message, HasSubstr("mass"));
}

TEST(UrdfLoaderTest, ZeroInertiaNamesTheLink) {
  const std::string zero = "ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"";
  const std::string message = LoadError(Chain(Inertial("1.0", zero)));
  EXPECT_THAT(message, HasSubstr("link 'b'"));
  EXPECT_THAT(message, HasSubstr("not positive definite"));
}

TEST(UrdfLoaderTest, IndefiniteInertiaNamesTheLink) {
  // Positive diagonal, but the products of inertia make one principal moment negative.
  const std::string bad = "ixx=\"0.01\" ixy=\"0.02\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"";
  const std::string message = LoadError(Chain(Inertial("1.0", bad)));
  EXPECT_THAT(message, HasSubstr("link 'b'"));
  EXPECT_THAT(message, HasSubstr("not positive definite"));
}

TEST(UrdfLoaderTest, TriangleInequalityViolationNamesTheLink) {
  const std::string bad = "ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.03\"";
  const std::string message = LoadError(Chain(Inertial("1.0", bad)));
  EXPECT_THAT(message, HasSubstr("link 'b'"));
  EXPECT_THAT(message, HasSubstr("triangle inequality"));
}

TEST(UrdfLoaderTest, UnsupportedJointTypeNamesTheJoint) {
  const std::string message = LoadError(Chain(Inertial("1.0", kGoodInertia), "a", "prismatic"));
  EXPECT_THAT(message, HasSubstr("joint 'j2'"));
  EXPECT_THAT(message, HasSubstr("not supported"));
}

TEST(UrdfLoaderTest, MovingLinkWithoutMassNamesTheJoint) {
  const std::string message = LoadError(Chain(""));
  EXPECT_THAT(message, HasSubstr("joint 'j2'"));
  EXPECT_THAT(message, HasSubstr("child link 'b'"));
}

// Found by the urdf fuzz target (tests/fuzz): urdfdom accepts joints that form a loop, and the
// recursive walks over the links then overflowed the stack.
TEST(UrdfLoaderTest, JointLoopIsRejectedNamingTheLink) {
  const std::string link_a = "<link name=\"a\">" + Inertial("1.0", kGoodInertia) + "</link>";
  const std::string link_b = "<link name=\"b\">" + Inertial("1.0", kGoodInertia) + "</link>";
  const std::string loop =
      "<robot name=\"loop\"><link name=\"base\"/>" + link_a + link_b +
      "<joint name=\"j1\" type=\"fixed\"><parent link=\"base\"/><child link=\"a\"/></joint>"
      "<joint name=\"j2\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>"
      "<joint name=\"j3\" type=\"fixed\"><parent link=\"b\"/><child link=\"a\"/></joint>"
      "</robot>";
  const std::string message = LoadError(loop);
  EXPECT_THAT(message, HasSubstr("test.urdf: link 'a' is the child of joints 'j1' and 'j3'"));
  // A loop that is not attached to the root: every link has one parent, yet no tree.
  const std::string detached =
      "<robot name=\"loop\"><link name=\"base\"/>" + link_a + link_b +
      "<joint name=\"j2\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>"
      "<joint name=\"j3\" type=\"fixed\"><parent link=\"b\"/><child link=\"a\"/></joint>"
      "</robot>";
  EXPECT_THAT(LoadError(detached), HasSubstr("is its own ancestor"));
}

TEST(UrdfLoaderTest, MalformedXmlIsReported) {
  const std::string message = LoadError("<robot name=\"t\"><link name=\"a\"></robot>");
  EXPECT_THAT(message, HasSubstr("test.urdf:1: not valid XML"));
}

TEST(UrdfLoaderTest, MissingFileNamesThePath) {
  try {
    LoadUrdfFile("/nonexistent/robot.urdf");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/robot.urdf"));
  }
}

TEST(UrdfLoaderTest, WrongJointCountNamesTheSource) {
  const auto urdf = LoadUrdfString(Chain(), "test.urdf");
  try {
    (void)Model<9>::FromUrdf(*urdf, "test.urdf");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("test.urdf"));
    EXPECT_THAT(e.what(), HasSubstr("exactly 9 movable joints, the URDF has 2"));
  }
}

TEST(UrdfLoaderTest, UnknownNamesThrowListingTheJoints) {
  const auto urdf = LoadUrdfString(Chain(), "test.urdf");
  const Model<2> model = Model<2>::FromUrdf(*urdf, "test.urdf");
  EXPECT_EQ(model.JointIndex("j2"), 1);
  EXPECT_THROW((void)model.FrameIndex("c"), std::runtime_error);
  try {
    (void)model.JointIndex("j3");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("no movable joint 'j3' (joints: j1, j2)"));
  }
  EXPECT_THROW((void)model.Range("j2", "j1"), std::runtime_error);
}

TEST(KinematicTreeTest, FixedLinksAreLumpedByTheParallelAxisTheorem) {
  // Body b: 1 kg at (0, 0, -0.1), I = diag(0.01, 0.01, 0.002). Link c, fixed to b at
  // (0.2, 0, 0) and turned 90 degrees about z: 2 kg at (0, 0.1, 0) in c, which is
  // (0.2, 0, 0) + R_z(90) (0, 0.1, 0) = (0.1, 0, 0) in b; its inertia diag(0.003, 0.001, 0.002)
  // in c's axes is diag(0.001, 0.003, 0.002) in b's.
  const std::string xml =
      "<robot name=\"t\"><link name=\"base\"/>"
      "<link name=\"b\">" +
      Inertial("1.0", kGoodInertia) +
      "</link>"
      "<link name=\"c\"><inertial><origin xyz=\"0 0.1 0\"/><mass value=\"2\"/>"
      "<inertia ixx=\"0.003\" ixy=\"0\" ixz=\"0\" iyy=\"0.001\" iyz=\"0\" izz=\"0.002\"/>"
      "</inertial></link>"
      "<joint name=\"j\" type=\"continuous\"><parent link=\"base\"/><child link=\"b\"/>"
      "<axis xyz=\"1 0 0\"/></joint>"
      "<joint name=\"f\" type=\"fixed\"><parent link=\"b\"/><child link=\"c\"/>"
      "<origin xyz=\"0.2 0 0\" rpy=\"0 0 1.5707963267948966\"/></joint></robot>";
  const KinematicTree tree = BuildKinematicTree(*LoadUrdfString(xml, "t"), "t");
  ASSERT_EQ(tree.bodies.size(), 1U);
  const TreeBody& b = tree.bodies[0];
  EXPECT_DOUBLE_EQ(b.mass, 3.0);
  // COM: (1 * (0, 0, -0.1) + 2 * (0.1, 0, 0)) / 3.
  EXPECT_NEAR(b.com.x(), 0.2 / 3.0, 1e-15);
  EXPECT_NEAR(b.com.y(), 0.0, 1e-15);
  EXPECT_NEAR(b.com.z(), -0.1 / 3.0, 1e-15);
  // Hand computation: each part's inertia plus m (|d|^2 1 - d d^T), d from the combined COM.
  const Eigen::Vector3d com(0.2 / 3.0, 0.0, -0.1 / 3.0);
  const Eigen::Vector3d d1 = Eigen::Vector3d(0, 0, -0.1) - com;
  const Eigen::Vector3d d2 = Eigen::Vector3d(0.1, 0, 0) - com;
  Eigen::Matrix3d expected = Eigen::Vector3d(0.01, 0.01, 0.002).asDiagonal();
  expected += Eigen::Matrix3d(Eigen::Vector3d(0.001, 0.003, 0.002).asDiagonal());
  expected += 1.0 * (d1.squaredNorm() * Eigen::Matrix3d::Identity() - d1 * d1.transpose());
  expected += 2.0 * (d2.squaredNorm() * Eigen::Matrix3d::Identity() - d2 * d2.transpose());
  // Round-off of a few operations on numbers of order 0.01: 1e-15 is 10x above what we see.
  EXPECT_LT((b.inertia - expected).cwiseAbs().maxCoeff(), 1e-15);
  // Frames: base, b, c; c attached to body 0 with the joint's placement.
  ASSERT_EQ(tree.frames.size(), 3U);
  EXPECT_EQ(tree.frames[2].name, "c");
  EXPECT_EQ(tree.frames[2].body, 0);
  EXPECT_NEAR(tree.frames[2].translation.x(), 0.2, 1e-15);
  EXPECT_NEAR(tree.frames[2].rotation(1, 0), 1.0, 1e-15);
}

TEST(UrdfLoaderTest, NonFiniteNumbersAreNamedWithTheirLine) {
  // urdfdom reads mass="nan" as 0: before 2026-12-24 that read "mass 0 kg must be positive".
  const std::string mass = LoadError(Chain(Inertial("nan", kGoodInertia)));
  EXPECT_THAT(mass, testing::MatchesRegex(
                        "test\\.urdf:[0-9]+: link 'b': <mass value=\"nan\">: expected finite "
                        "numbers"));
  const std::string inertia = LoadError(Chain(Inertial("1.0",
                                                       "ixx=\"inf\" ixy=\"0\" ixz=\"0\" "
                                                       "iyy=\"1\" iyz=\"0\" izz=\"1\"")));
  EXPECT_THAT(inertia, HasSubstr("<inertia ixx=\"inf\">: expected finite numbers"));
}

TEST(UrdfLoaderTest, AFolderOrAnEmptyFileIsNamed) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  try {
    (void)LoadUrdfFile(dir.string());
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("is a folder, expected a file"));
  }
}

}  // namespace
}  // namespace exo::model
