#!/usr/bin/env bash
# Dynamic-object ablations after seed 000 (tables 10 and 11) on synthetic sequences with people (indoor,
# RGB-D) and cars (driving, stereo): what the moving points do for the camera (used as if static, discarded,
# used through the object model in the joint window BA), how the object points' depth enters the BA (2D
# only, as the right u of a (virtual) stereo reprojection, as point-to-plane terms at 2D:3D ratios), and
# the front end's keyframe strategy. Prints a markdown table of the camera ATE and the per-object medians
# of `dynoflow eval objects`. Usage:
#   scripts/ablations_objects.sh <dynoflow binary> <work dir> [frames] [seed]
set -euo pipefail
bin=${1:?usage: ablations_objects.sh <dynoflow binary> <work dir> [frames] [seed]}
work=${2:?usage: ablations_objects.sh <dynoflow binary> <work dir> [frames] [seed]}
frames=${3:-60}
seed=${4:-3}
mkdir -p "$work"

bk="--set pipeline.objects=true --set backend.enabled=true"
# preset|variant|--set options
runs=(
  "indoor|moving points used as static (masks none)|--masks none"
  "indoor|discarded; objects by the estimator alone|--set pipeline.objects=true"
  "indoor|discarded; BA of cameras only|$bk --set backend.dynamic_points=false"
  "indoor|object model: 2D only|$bk --set backend.object_depth=none"
  "indoor|object model: depth as virtual-stereo right u (default)|$bk"
  "indoor|object model: 2D:3D point-to-plane 10:1|$bk --set backend.object_depth=point_to_plane --set backend.reprojection_to_point_to_plane_ratio=10"
  "indoor|object model: 2D:3D point-to-plane 5:1|$bk --set backend.object_depth=point_to_plane --set backend.reprojection_to_point_to_plane_ratio=5"
  "indoor|object model: 2D:3D point-to-plane 2:1|$bk --set backend.object_depth=point_to_plane --set backend.reprojection_to_point_to_plane_ratio=2"
  "indoor|object model: 2D:3D point-to-plane 1:1|$bk --set backend.object_depth=point_to_plane --set backend.reprojection_to_point_to_plane_ratio=1"
  "indoor|object model: 2D:3D point-to-plane 1:2|$bk --set backend.object_depth=point_to_plane --set backend.reprojection_to_point_to_plane_ratio=0.5"
  "indoor|object model: 2D:3D point-to-plane 1:4|$bk --set backend.object_depth=point_to_plane --set backend.reprojection_to_point_to_plane_ratio=0.25"
  "indoor|object model: 2D:3D point-to-plane 1:100 (about 3D only)|$bk --set backend.object_depth=point_to_plane --set backend.reprojection_to_point_to_plane_ratio=0.01"
  "indoor|object model; keyframes every frame|$bk --set odometry.keyframe.max_interval=1"
  "indoor|object model; keyframes at most every 20 frames, 30 px|$bk --set odometry.keyframe.max_interval=20 --set odometry.keyframe.min_parallax_px=30"
  "driving|moving points used as static (masks none)|--masks none"
  "driving|discarded; objects by the estimator alone|--set pipeline.objects=true"
  "driving|discarded; BA of cameras only|$bk --set backend.dynamic_points=false"
  "driving|object model: 2D only|$bk --set backend.object_depth=none"
  "driving|object model: depth as stereo right u (default)|$bk"
)

echo "| sequence | variant | camera ATE (m) | camera ATE (deg) | object centre ATE (m) | object motion (m/frame) | object motion (deg/frame) |"
echo "|---|---|---|---|---|---|---|"
for r in "${runs[@]}"; do
  IFS='|' read -r preset name sets <<< "$r"
  seq="$work/${preset}_${frames}_${seed}"
  [ -d "$seq" ] || "$bin" synth --preset "$preset" --frames "$frames" --seed "$seed" --out "$seq" > /dev/null
  out="$work/run_$(echo "$preset $name" | tr -c 'a-zA-Z0-9' '_')"
  # shellcheck disable=SC2086  # $sets holds several options
  "$bin" run --path "$seq" $sets --out "$out" > /dev/null 2>&1
  ate=$("$bin" eval traj --gt "$out/gt_camera_trajectory.tum" --est "$out/camera_trajectory.tum" |
        awk '/ATE \(RMSE\)/ {print $3 " | " $5}')
  objects="- | - | -"
  if [ -s "$out/object_trajectories.csv" ]; then
    objects=$("$bin" eval objects --gt "$seq" --est "$out" |
              awk '/medians over [0-9]+ objects/ {for (i = 1; i <= NF; ++i) { if ($i == "ATE") c = $(i + 1); if ($i == "motion") m = $(i + 1); if ($i == "m/frame,") d = $(i + 1) } print c " | " m " | " d}')
  fi
  echo "| $preset | $name | $ate | $objects |"
done
