# Multi-object tracking: ByteTrack with a box Kalman filter and 3D re-association, object state and motion
# filter, cuboids (from points, monocular from a 2D box and a size prior), output rows, and the per-object 3D
# state estimator from instance masks and depth (object_estimator).
dynoflow_module(tracking
  SOURCES box_kalman.cc byte_tracker.cc object_state.cc cuboid.cc size_priors.cc track_output.cc
          object_estimator.cc monocular_objects.cc
  DEPS dynoflow::perception dynoflow::io dynoflow::geometry dynoflow::common opencv_core opencv_imgproc opencv_flann
       Eigen3::Eigen TBB::tbb
  TESTS box_kalman_test.cc byte_tracker_test.cc object_state_test.cc cuboid_test.cc track_output_test.cc
        mot_test.cc object_estimator_test.cc monocular_objects_test.cc
  TEST_DEPS dynoflow::eval dynoflow::synth)
