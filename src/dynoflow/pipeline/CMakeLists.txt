dynoflow_module(pipeline
  SOURCES pipeline.cc benchmark.cc object_stage.cc object_backend.cc keyframe_graph.cc depth_source.cc dynamic_masks.cc
  DEPS dynoflow::odometry dynoflow::optimization dynoflow::tracking dynoflow::perception dynoflow::flow dynoflow::io dynoflow::geometry dynoflow::common yaml-cpp nlohmann_json::nlohmann_json fmt::fmt spdlog::spdlog opencv_video opencv_calib3d TBB::tbb
  TESTS pipeline_test.cc benchmark_test.cc dynamic_masks_test.cc object_backend_test.cc keyframe_graph_test.cc
        depth_source_test.cc object_stage_test.cc
  TEST_DEPS dynoflow::synth dynoflow::eval)
