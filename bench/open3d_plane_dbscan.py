#!/usr/bin/env python3
"""Comparison pipeline for docs/perception.md (evaluation only, not a tasc dependency).

The textbook Open3D 0.16 grounding (Debian python3-open3d): depth -> point cloud, a 5 mm voxel grid, the dominant
plane by RANSAC (segment_plane), the points on the camera side of it (1 cm .. 60 cm above),
DBSCAN (cluster_dbscan) on those, clusters of at least --min-points points counted as objects.
Prints one line per frame: name, median wall time of the grounding (cloud + plane + DBSCAN, not
the file reading) over --repeat runs, number of clusters; writes an overlay PNG per frame when
--overlay-dir is given. Run on one core for the comparison:

  OMP_NUM_THREADS=1 taskset -c 1 /usr/bin/python3 bench/open3d_plane_dbscan.py \
      --captures ../shared/real-captures table_a table_b table_c table_d table_e
"""
import argparse
import json
import statistics
import time

import cv2
import numpy as np
import open3d as o3d


def ground(depth_mm, K, args):
    h, w = depth_mm.shape
    intr = o3d.camera.PinholeCameraIntrinsic(w, h, K["fx"], K["fy"], K["cx"], K["cy"])
    img = o3d.geometry.Image(depth_mm)
    pcd = o3d.geometry.PointCloud.create_from_depth_image(img, intr, depth_scale=1000.0, depth_trunc=3.0,
                                                          project_valid_depth_only=True)
    if args.voxel > 0:
        pcd = pcd.voxel_down_sample(args.voxel)
    model, inliers = pcd.segment_plane(distance_threshold=0.01, ransac_n=3, num_iterations=1000)
    a, b, c, d = model
    if d < 0:  # camera (origin) on the positive side
        a, b, c, d = -a, -b, -c, -d
    pts = np.asarray(pcd.points)
    height = pts @ np.array([a, b, c]) + d
    keep = np.nonzero((height > 0.01) & (height < 0.6))[0]
    above = pcd.select_by_index(keep)
    labels = np.asarray(above.cluster_dbscan(eps=args.eps, min_points=10))
    counts = np.bincount(labels[labels >= 0]) if (labels >= 0).any() else np.zeros(0, int)
    objects = [k for k, n in enumerate(counts) if n >= args.min_points]
    return pts[keep], labels, objects


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--captures", required=True)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--voxel", type=float, default=0.005, help="voxel grid size, m (0 = full resolution)")
    p.add_argument("--eps", type=float, default=0.02)
    p.add_argument("--min-points", type=int, default=30)
    p.add_argument("--overlay-dir")
    p.add_argument("frames", nargs="+")
    args = p.parse_args()
    cam = json.load(open(f"{args.captures}/camera_params.json"))
    K = {"fx": cam["fx"], "fy": cam["fy"], "cx": cam["x_offset"], "cy": cam["y_offset"]}
    for name in args.frames:
        depth = cv2.imread(f"{args.captures}/{name}-depth.png", cv2.IMREAD_UNCHANGED)
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            pts, labels, objects = ground(depth, K, args)
            times.append(time.perf_counter() - t0)
        print(f"{name}: {1e3 * statistics.median(times):.1f} ms, {len(objects)} clusters")
        if args.overlay_dir:
            rgb = cv2.imread(f"{args.captures}/{name}-color.png")
            u = np.round(pts[:, 0] / pts[:, 2] * K["fx"] + K["cx"]).astype(int)
            v = np.round(pts[:, 1] / pts[:, 2] * K["fy"] + K["cy"]).astype(int)
            rng = np.random.default_rng(0)
            for k in objects:
                m = labels == k
                colour = rng.integers(0, 255, 3)
                rgb[v[m], u[m]] = (0.5 * rgb[v[m], u[m]] + 0.5 * colour).astype(np.uint8)
                cv2.putText(rgb, str(k), (int(u[m].mean()), int(v[m].mean())), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                            (255, 255, 255), 1)
            cv2.imwrite(f"{args.overlay_dir}/open3d-{name}.png", rgb)


if __name__ == "__main__":
    main()
