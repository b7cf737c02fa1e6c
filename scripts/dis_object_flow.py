#!/usr/bin/python3
"""DIS flow on one instance of a dynoflow sequence against its rendered flow (docs/RESULTS.md, "Objects the
flow and ICP lost"). Needs Debian's python3-opencv and python3-numpy (not project dependencies).

  dis_object_flow.py SEQ ID FIRST LAST   per frame k in [FIRST, LAST): the instance's median true flow
                                         k -> k+1, DIS's median and 90th-percentile endpoint error on it,
                                         and DIS's median endpoint error on the background

DIS as the run's default config sets it (config.yaml's odometry.flow.dis): finest scale 2, patch 8,
stride 4, 12 gradient-descent iterations, no variational refinement.
"""
import sys

import cv2
import numpy as np


def read_flo(path):
    with open(path, "rb") as f:
        if np.fromfile(f, np.float32, 1)[0] != 202021.25:
            sys.exit(f"{path}: not a .flo file")
        w, h = np.fromfile(f, np.int32, 2)
        return np.fromfile(f, np.float32, 2 * w * h).reshape(h, w, 2)


def main(argv):
    if len(argv) != 5:
        sys.exit(__doc__)
    seq, oid, first, last = argv[1], int(argv[2]), int(argv[3]), int(argv[4])
    dis = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM)
    dis.setFinestScale(2)
    dis.setPatchSize(8)
    dis.setPatchStride(4)
    dis.setGradientDescentIterations(12)
    dis.setVariationalRefinementIterations(0)
    dis.setUseMeanNormalization(True)
    dis.setUseSpatialPropagation(True)
    for k in range(first, last):
        a = cv2.imread(f"{seq}/image_0/{k:06d}.png", cv2.IMREAD_GRAYSCALE)
        b = cv2.imread(f"{seq}/image_0/{k + 1:06d}.png", cv2.IMREAD_GRAYSCALE)
        mask = cv2.imread(f"{seq}/semantic/{k:06d}.png", cv2.IMREAD_UNCHANGED)
        if a is None or b is None or mask is None:
            sys.exit(f"{seq}: frame {k} or {k + 1} cannot be read")
        truth = read_flo(f"{seq}/flow/{k:06d}.flo")
        flow = dis.calc(a, b, None)
        valid = np.isfinite(truth[..., 0])
        on = (mask == oid) & valid
        if not on.any():
            print(f"{k}: instance {oid} not seen")
            continue
        err = np.linalg.norm(flow[on] - truth[on], axis=1)
        bg = np.linalg.norm(flow[(mask == 0) & valid] - truth[(mask == 0) & valid], axis=1)
        print(f"{k}: {on.sum()} px, true |flow| {np.median(np.linalg.norm(truth[on], axis=1)):.1f} px, "
              f"EPE median {np.median(err):.2f} p90 {np.percentile(err, 90):.2f} px, background EPE median "
              f"{np.median(bg):.2f} px")


if __name__ == "__main__":
    main(sys.argv)
