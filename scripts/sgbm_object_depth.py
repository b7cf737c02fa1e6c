#!/usr/bin/python3
"""SGBM depth on a dynoflow sequence's instances against its rendered depth (docs/RESULTS.md, "The boxes
through SGBM"). Needs Debian's python3-opencv and python3-numpy (not project dependencies).

  sgbm_object_depth.py SEQ edges FRAME ID   one instance's depth error by distance to a nearer instance
  sgbm_object_depth.py SEQ interior         every instance's interior (5 px from any edge) error by range

The matcher is DepthSource's: StereoSGBM, block 5, P1 = 8 * 25, P2 = 32 * 25, 3-way mode.
"""
import sys

import cv2
import numpy as np


def load(seq, f):
    left = cv2.imread(f"{seq}/image_0/{f:06d}.png", 0)
    right = cv2.imread(f"{seq}/image_1/{f:06d}.png", 0)
    gt = cv2.imread(f"{seq}/depth/{f:06d}.png", -1).astype(np.float32) / 256.0
    labels = cv2.imread(f"{seq}/semantic/{f:06d}.png", -1).astype(np.int32)
    p1 = [l for l in open(f"{seq}/calib.txt") if l.startswith("P1:")][0].split()[1:]
    fb = -float(p1[3])
    num = min(256, max(16, (int(fb / 2.0) + 15) // 16 * 16))
    sgbm = cv2.StereoSGBM_create(0, num, 5, 8 * 25, 32 * 25, 1, 0, 10, 100, 2, cv2.STEREO_SGBM_MODE_SGBM_3WAY)
    d = sgbm.compute(left, right).astype(np.float32) / 16.0
    return np.where(d > 0, fb / np.maximum(d, 1e-6), 0), gt, labels, fb


def edges(seq, f, oid):
    z, gt, labels, _ = load(seq, f)
    own = labels == oid
    own_depth = np.median(gt[own])
    nearer = np.zeros_like(own)
    for k in np.unique(labels):
        if k not in (0, oid) and np.median(gt[labels == k]) < own_depth:
            nearer |= labels == k
    dist = cv2.distanceTransform((~nearer).astype(np.uint8), cv2.DIST_L2, 3)
    valid = own & (z > 0)
    print(f"instance {oid}, frame {f}: {own.sum()} px, rendered median depth {own_depth:.2f} m")
    for lo, hi in ((0, 1.5), (1.5, 2.5), (2.5, 3.5), (3.5, 5), (5, 1e9)):
        sel = valid & (dist >= lo) & (dist < hi)
        if sel.any():
            e = (z - gt)[sel]
            print(f"  {lo:g}-{hi:g} px from a nearer instance: {sel.sum():5d} px, error median {np.median(e):+.3f} m, "
                  f"p10 {np.percentile(e, 10):+.3f}, p90 {np.percentile(e, 90):+.3f}, share > 0.5 m too near "
                  f"{np.mean(e < -0.5):.2f}")


def interior(seq):
    rows = []
    for f in range(0, 60, 6):
        z, gt, labels, fb = load(seq, f)
        edge = np.zeros(labels.shape, bool)
        for dy, dx in ((0, 1), (1, 0), (0, -1), (-1, 0)):
            edge |= labels != np.roll(np.roll(labels, dy, 0), dx, 1)
        far = cv2.distanceTransform((~edge).astype(np.uint8), cv2.DIST_L2, 3)
        for k in np.unique(labels):
            sel = (labels == k) & (far >= 5) & (z > 0) & (gt > 0)
            if k == 0 or sel.sum() < 30:
                continue
            depth = np.median(gt[sel])
            error = np.median(z[sel] - gt[sel])
            rows.append((depth, error, error / (depth * depth / fb * 0.5)))  # sigma of 0.5 px of disparity
    for lo, hi in ((0, 10), (10, 20), (20, 30), (30, 45), (45, 80)):
        r = [x for x in rows if lo <= x[0] < hi]
        if r:
            print(f"{lo:2d}-{hi:2d} m: {len(r):3d} instances, median interior error {np.median([x[1] for x in r]):+.3f} m, "
                  f"{np.median([x[2] for x in r]):+.2f} sigma (0.5 px)")


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[2] == "edges":
        edges(sys.argv[1], int(sys.argv[3]), int(sys.argv[4]))
    elif len(sys.argv) == 3 and sys.argv[2] == "interior":
        interior(sys.argv[1])
    else:
        sys.exit(__doc__)
