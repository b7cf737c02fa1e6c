#include "dynoflow/pipeline/object_stage.h"

#include <gtest/gtest.h>

#include "dynoflow/synth/generator.h"

namespace dynoflow::pipeline {
namespace {

// How the object stage gets frame k's stereo depth.
enum class Prefetch { kNone, kInstanceRows, kOtherRows, kPreviousFrame };

// Four frames of synthetic stereo driving (seed 3) through an object stage with ground-truth camera poses
// and dense flow; the last frame's object estimates.
std::vector<tracking::ObjectEstimate> RunDriving(Prefetch prefetch) {
  synth::SynthOptions options;
  options.preset = "driving";
  options.frames = 4;
  options.seed = 3;
  const synth::SceneGenerator generator(options);
  ObjectStage stage(generator.Info(), odometry::OdometryMode::kStereo, flow::PointTrackerOptions{});
  EXPECT_TRUE(stage.enabled());
  TimingStats timings;
  cv::Mat prev_flow;
  std::optional<io::FrameInput> previous;
  std::vector<tracking::ObjectEstimate> objects;
  for (int k = 0; k < options.frames; ++k) {
    const io::FrameInput frame = generator.Render(k);
    switch (prefetch) {
      case Prefetch::kNone:
        break;
      case Prefetch::kInstanceRows:
        stage.PrefetchDepth(frame, frame.instance_mask);
        break;
      case Prefetch::kOtherRows:
        stage.PrefetchDepth(frame, frame.instance_mask.rowRange(0, frame.instance_mask.rows / 2));
        break;
      case Prefetch::kPreviousFrame:
        if (previous) stage.PrefetchDepth(*previous, previous->instance_mask);
        break;
    }
    ObjectStage::Input input;
    input.instance_mask = frame.instance_mask;
    for (const io::ObjectGt& o : frame.objects_gt) input.classes[o.id.value()] = o.cls;
    input.T_w_c = *frame.T_w_c_gt;
    input.flow_fw = prev_flow;
    input.flow_bw = prev_flow.empty() ? cv::Mat() : frame.flow_bw;
    objects = stage.Process(frame, std::move(input), timings).objects;
    prev_flow = frame.flow_fw;
    previous = frame;
  }
  return objects;
}

// Matching the stereo pair while the front end runs changes nothing: a prefetch of the instances' rows is
// used, and one of other rows or of another frame is matched again.
TEST(ObjectStageTest, PrefetchedDepthGivesTheSameObjects) {
  const std::vector<tracking::ObjectEstimate> reference = RunDriving(Prefetch::kNone);
  ASSERT_GE(reference.size(), 3u);
  int with_points = 0;
  for (const tracking::ObjectEstimate& o : reference) with_points += o.num_points > 0 ? 1 : 0;
  EXPECT_GE(with_points, 3);
  for (const Prefetch prefetch : {Prefetch::kInstanceRows, Prefetch::kOtherRows, Prefetch::kPreviousFrame}) {
    const std::vector<tracking::ObjectEstimate> objects = RunDriving(prefetch);
    ASSERT_EQ(objects.size(), reference.size()) << static_cast<int>(prefetch);
    for (size_t i = 0; i < objects.size(); ++i) {
      EXPECT_EQ(objects[i].state.id, reference[i].state.id);
      EXPECT_EQ(objects[i].num_points, reference[i].num_points);
      EXPECT_EQ(objects[i].state.T_w_o.matrix(), reference[i].state.T_w_o.matrix()) << static_cast<int>(prefetch);
      EXPECT_EQ(objects[i].state.size, reference[i].state.size);
    }
  }
}

}  // namespace
}  // namespace dynoflow::pipeline
