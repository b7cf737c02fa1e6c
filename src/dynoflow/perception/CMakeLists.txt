# Perception: detector backends (YOLOX ONNX, Darknet, files, ground-truth oracle), instance masks from boxes
# (depth and flow cues, mean-field CRF) and motion segmentation (ego-motion-compensated residuals,
# per-instance decisions, class-agnostic rigid clustering).
dynoflow_module(perception
  SOURCES coco_classes.cc detector.cc dnn_detection.cc yolox_detector.cc darknet_detector.cc file_detector.cc
          gt_detector.cc motion_segmentation.cc rigid_clustering.cc mask_refinement.cc box_mask.cc instance_boxes.cc
  DEPS dynoflow::io dynoflow::geometry dynoflow::common opencv_core opencv_imgproc opencv_dnn Eigen3::Eigen
  TESTS detector_test.cc file_detector_test.cc gt_detector_test.cc yolox_detector_test.cc darknet_detector_test.cc
        motion_segmentation_test.cc rigid_clustering_test.cc mask_refinement_test.cc box_mask_test.cc
        instance_boxes_test.cc
  TEST_DEPS dynoflow::synth dynoflow::eval)
