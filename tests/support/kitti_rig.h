#pragma once
// A KITTI-like rectified stereo rig for synthetic tests: 1242 x 375, f = 718.856 px, 0.54 m baseline.

#include <Eigen/Core>

#include "dynoflow/geometry/camera.h"
#include "dynoflow/geometry/se3.h"

namespace dynoflow::test {

inline geometry::StereoRig KittiRig() {
  geometry::StereoRig rig;
  rig.left.width = rig.right.width = 1242;
  rig.left.height = rig.right.height = 375;
  rig.left.fx = rig.left.fy = rig.right.fx = rig.right.fy = 718.856;
  rig.left.cx = rig.right.cx = 607.193;
  rig.left.cy = rig.right.cy = 185.216;
  rig.T_l_r = geometry::SE3d(geometry::SO3d(), Eigen::Vector3d(0.54, 0, 0));
  return rig;
}

}  // namespace dynoflow::test
