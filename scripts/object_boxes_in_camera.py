#!/usr/bin/python3
"""Ground-truth and estimated object boxes of a run, each in its own camera's frame (docs/RESULTS.md, "The
boxes through SGBM"): where a box sits relative to the camera that saw it, free of the world alignment.

  object_boxes_in_camera.py SEQ RUN [IDS]         per frame: each ground-truth object (IDS: comma-separated)
                                                  and the nearest estimate within 4 m, centre (x right, y down,
                                                  z ahead), size and yaw about the camera's y (deg, mod 180)
  object_boxes_in_camera.py SEQ RUN --yaw         per object with 20 such frames: median yaw error (deg)
"""
import csv
import math
import statistics
import sys


def rotation(qx, qy, qz, qw):
    return [[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
            [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
            [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)]]


def cameras(path):  # TUM rows in frame order: (R_w_c, t_w_c)
    out = []
    for line in open(path):
        if line.strip() and not line.startswith("#"):
            v = [float(x) for x in line.split()]
            out.append((rotation(*v[4:8]), v[1:4]))
    return out


def in_camera(cam, p):
    R, t = cam
    d = [p[i] - t[i] for i in range(3)]
    return [sum(R[j][i] * d[j] for j in range(3)) for i in range(3)]


def centre(row):
    return [float(row[f"T_w_o_{i}3"]) for i in range(3)]


def yaw_in_camera(row, cam):
    R = [[float(row[f"T_w_o_{i}{j}"]) for j in range(3)] for i in range(3)]
    Rc = cam[0]
    R = [[sum(Rc[k][i] * R[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    return (math.degrees(math.atan2(R[0][2], R[0][0])) + 90) % 180 - 90


def pairs(seq, run):
    gt_cams, est_cams = cameras(f"{run}/gt_camera_trajectory.tum"), cameras(f"{run}/camera_trajectory.tum")
    by_frame = {}
    for row in csv.DictReader(open(f"{run}/object_trajectories.csv")):
        by_frame.setdefault(int(row["frame"]), []).append(row)
    for g in csv.DictReader(open(f"{seq}/objects_gt.csv")):
        f = int(g["frame"])
        c_gt = in_camera(gt_cams[f], centre(g))
        best = None
        for e in by_frame.get(f, []):
            c = in_camera(est_cams[f], centre(e))
            d = math.dist(c, c_gt)
            if d < 4 and (best is None or d < best[0]):
                best = (d, c, e)
        yield f, g, c_gt, yaw_in_camera(g, gt_cams[f]), best, est_cams[f]


def size(row):
    return "%.2f,%.2f,%.2f" % (float(row["length"]), float(row["width"]), float(row["height"]))


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    seq, run = argv[1], argv[2]
    if len(argv) > 3 and argv[3] == "--yaw":
        errors = {}
        for f, g, _, yaw_gt, best, cam in pairs(seq, run):
            if best:
                d = abs((yaw_in_camera(best[2], cam) - yaw_gt + 90) % 180 - 90)
                errors.setdefault(int(g["object_id"]), []).append(d)
        print(" ".join(f"{k}: {statistics.median(v):.0f} deg" for k, v in sorted(errors.items()) if len(v) >= 20))
        return
    wanted = {int(x) for x in argv[3].split(",")} if len(argv) > 3 else None
    for f, g, c_gt, yaw_gt, best, cam in pairs(seq, run):
        if wanted and int(g["object_id"]) not in wanted:
            continue
        line = "f %3d id %3s gt c=(%6.2f %5.2f %6.2f) sz=%s yaw=%6.1f" % (f, g["object_id"], *c_gt, size(g), yaw_gt)
        if best:
            d, c, e = best
            line += " | est %3s d=%.2f c=(%6.2f %5.2f %6.2f) sz=%s yaw=%6.1f" % (
                e["object_id"], d, *c, size(e), yaw_in_camera(e, cam))
        print(line)


if __name__ == "__main__":
    main(sys.argv)
