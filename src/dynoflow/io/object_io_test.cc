#include "dynoflow/io/object_io.h"

#include <fstream>
#include <iterator>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "dynoflow/io/format_test.h"
#include "tests/support/test_data.h"

namespace dynoflow::io {
namespace {

using ::testing::HasSubstr;
using test::InputErrorMessage;
using test::PoseDifference;

geometry::SE3d Pose(double yaw, const Eigen::Vector3d& t) {
  return geometry::SE3d(geometry::SO3d::Exp(Eigen::Vector3d(0.05, yaw, -0.02)), t);
}

std::vector<ObjectTrajectoryRow> TrajectoryRows() {
  std::vector<ObjectTrajectoryRow> rows(2);
  rows[0] = {3, 1403715273262142976, 7, ObjectClass::kCar, Pose(0.3, {10.5, -1.25, 30.0 / 7}),
             {1.0 / 3, 0, -2}, {0, 0.01, 1e-12}, {4.2, 1.8, 1.5}};
  rows[1] = {4, 1403715273362142976, 2, ObjectClass::kPedestrian, Pose(-3.0, {-0.1, 0.2, 12}),
             {0.5, 0, 0}, {0, 0, 0}, {0.8, 0.6, 1.75}};
  return rows;
}

TEST(ObjectTrajectoriesTest, RoundTrip) {
  dynoflow::test::TempDir dir;
  const auto file = dir.path() / "object_trajectories.csv";
  const auto rows = TrajectoryRows();
  WriteObjectTrajectories(file, rows);
  const auto read = ReadObjectTrajectories(file);
  ASSERT_EQ(read.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(read[i].frame, rows[i].frame);
    EXPECT_EQ(read[i].t_ns, rows[i].t_ns);
    EXPECT_EQ(read[i].object_id, rows[i].object_id);
    EXPECT_EQ(read[i].cls, rows[i].cls);
    EXPECT_LT(PoseDifference(read[i].T_w_o, rows[i].T_w_o), 1e-15);
    EXPECT_EQ(read[i].v_w, rows[i].v_w);
    EXPECT_EQ(read[i].omega_w, rows[i].omega_w);
    EXPECT_EQ(read[i].size, rows[i].size);
  }
}

TEST(ObjectsGtTest, RoundTrip) {
  dynoflow::test::TempDir dir;
  const auto file = dir.path() / "objects_gt.csv";
  const std::vector<ObjectGtRow> rows = {{0, 1, ObjectClass::kCyclist, true, Pose(1.0, {1, 2, 3}), {1.7, 0.6, 1.7}},
                                         {0, 2, ObjectClass::kTruck, false, Pose(0.0, {-5, 0, 1e3}), {9, 2.5, 3.5}},
                                         {1, 1, ObjectClass::kUnknown, true, Pose(-1.0, {1, 2, 4}), {1.7, 0.6, 1.7}}};
  WriteObjectsGt(file, rows);
  const auto read = ReadObjectsGt(file);
  ASSERT_EQ(read.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(read[i].frame, rows[i].frame);
    EXPECT_EQ(read[i].object_id, rows[i].object_id);
    EXPECT_EQ(read[i].cls, rows[i].cls);
    EXPECT_EQ(read[i].moving, rows[i].moving);
    EXPECT_LT(PoseDifference(read[i].T_w_o, rows[i].T_w_o), 1e-15);
    EXPECT_EQ(read[i].size, rows[i].size);
  }
}

TEST(ObjectPosesTest, RoundTrip) {
  dynoflow::test::TempDir dir;
  const auto file = dir.path() / "object_pose.txt";
  const std::vector<ObjectPoseRow> rows = {{0, 1, cv::Rect2d(10.5, 20.25, 30, 40), {1, -0.5, 12.75}, 1.5},
                                           {2, 4, cv::Rect2d(0, 0, 0, 0), {-3, 1.2, 7}, -0.1}};
  WriteObjectPoses(file, rows);
  const auto read = ReadObjectPoses(file);
  ASSERT_EQ(read.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(read[i].frame, rows[i].frame);
    EXPECT_EQ(read[i].object_id, rows[i].object_id);
    EXPECT_EQ(read[i].box, rows[i].box);
    EXPECT_EQ(read[i].t_c_o, rows[i].t_c_o);
    EXPECT_EQ(read[i].ry, rows[i].ry);
  }
}

TEST(ObjectPosesTest, ReadsVdoSlamStyleRows) {
  dynoflow::test::TempDir dir;
  const auto file = dir.path() / "object_pose.txt";
  dynoflow::test::WriteFile(file, "0 1 296.7 161.8 455.2 292.0 -4.55 1.65 14.67 -1.54\n");
  const auto read = ReadObjectPoses(file);
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].box.x, 296.7);
  EXPECT_NEAR(read[0].box.br().x, 455.2, 1e-12);
  EXPECT_NEAR(read[0].box.height, 292.0 - 161.8, 1e-12);
  EXPECT_EQ(read[0].t_c_o, Eigen::Vector3d(-4.55, 1.65, 14.67));
  EXPECT_EQ(read[0].ry, -1.54);
}

TEST(ObjectClassTest, VehiclesAreTheFourWheeledAndLarger) {
  for (const ObjectClass c : {ObjectClass::kCar, ObjectClass::kVan, ObjectClass::kTruck, ObjectClass::kBus,
                              ObjectClass::kTram}) {
    EXPECT_TRUE(IsVehicle(c)) << ToString(c);
  }
  for (const ObjectClass c : {ObjectClass::kPedestrian, ObjectClass::kCyclist, ObjectClass::kMotorcycle,
                              ObjectClass::kMisc, ObjectClass::kUnknown}) {
    EXPECT_FALSE(IsVehicle(c)) << ToString(c);
  }
}

TEST(ObjectsGtTest, UnknownClassNameReadsAsUnknown) {
  dynoflow::test::TempDir dir;
  const auto file = dir.path() / "objects_gt.csv";
  WriteObjectsGt(file, {{0, 1, ObjectClass::kCar, true, Pose(0, {0, 0, 0}), {1, 1, 1}}});
  std::string text = dynoflow::test::ReadFile(file);
  text.replace(text.find(",car,"), 5, ",Spaceship,");
  dynoflow::test::WriteFile(file, text);
  const auto read = ReadObjectsGt(file);
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].cls, ObjectClass::kUnknown);
}

TEST(ObjectIoTest, BadInputNamesFileAndLine) {
  dynoflow::test::TempDir dir;
  const auto csv = dir.path() / "objects_gt.csv";
  WriteObjectsGt(csv, {});
  std::string header;
  {
    std::ifstream in(csv);
    std::getline(in, header);
  }
  const std::string good = "0,1,car,1,1,0,0,0,0,1,0,0,0,0,1,0,4,2,1.5\n";
  const auto expect_gt_error = [&](const std::string& body, const std::string& text, int64_t num_frames = -1) {
    dynoflow::test::WriteFile(csv, header + "\n" + body);
    EXPECT_THAT(InputErrorMessage([&] { ReadObjectsGt(csv, num_frames); }), HasSubstr(csv.string() + text)) << body;
  };
  expect_gt_error(good + "1,1,car,1,1,0,0,0,0,1,0,0,0,0,1,0,4,2\n", ":3: expected 19 columns, got 18");
  expect_gt_error("0,1,car,1,1,0,0,0,0,1,0,0,0,0,1,zero,4,2,1.5\n", ":2: expected a number, got 'zero'");
  expect_gt_error("0,1,car,yes,1,0,0,0,0,1,0,0,0,0,1,0,4,2,1.5\n", ":2: expected 0 or 1, got 'yes'");
  expect_gt_error(good + good, ":3: object 1 appears twice in frame 0");
  expect_gt_error("5,1,car,1,1,0,0,0,0,1,0,0,0,0,1,0,4,2,1.5\n", ":2: frame 5 out of range [0, 5)", 5);
  expect_gt_error("0,1,car,1,2,0,0,0,0,1,0,0,0,0,1,0,4,2,1.5\n", ":2: the 3x3 part is not a rotation");

  dynoflow::test::WriteFile(csv, "frame,object,class\n" + good);
  EXPECT_THAT(InputErrorMessage([&] { ReadObjectsGt(csv); }), HasSubstr(csv.string() + ":1: expected the header"));
  EXPECT_THAT(InputErrorMessage([&] { ReadObjectTrajectories(csv); }),
              HasSubstr(csv.string() + ":1: expected the header"));
  dynoflow::test::WriteFile(csv, "");
  EXPECT_THAT(InputErrorMessage([&] { ReadObjectsGt(csv); }), HasSubstr(csv.string() + ": empty file"));

  const auto traj = dir.path() / "object_trajectories.csv";
  WriteObjectTrajectories(traj, TrajectoryRows());
  const std::string text = dynoflow::test::ReadFile(traj);
  dynoflow::test::WriteFile(traj, text + "5,0.5,1,car,1\n");
  EXPECT_THAT(InputErrorMessage([&] { ReadObjectTrajectories(traj); }),
              HasSubstr(traj.string() + ":4: expected 25 columns, got 5"));

  const auto poses = dir.path() / "object_pose.txt";
  dynoflow::test::WriteFile(poses, "0 1 1 2 3 4 5 6 7 0.1\n0 2 1 2 3 4 5 6 7\n");
  EXPECT_THAT(InputErrorMessage([&] { ReadObjectPoses(poses); }),
              HasSubstr(poses.string() + ":2: expected 10 columns, got 9"));
  dynoflow::test::WriteFile(poses, "0 1 5 2 3 4 5 6 7 0.1\n");
  EXPECT_THAT(InputErrorMessage([&] { ReadObjectPoses(poses); }), HasSubstr(poses.string() + ":1: box corners"));
  dynoflow::test::WriteFile(poses, "0 1.5 1 2 3 4 5 6 7 0.1\n");
  EXPECT_THAT(InputErrorMessage([&] { ReadObjectPoses(poses); }),
              HasSubstr(poses.string() + ":1: expected an integer, got '1.5'"));
}

}  // namespace
}  // namespace dynoflow::io
