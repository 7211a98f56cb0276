#!/usr/bin/env python3
"""Comparison pipeline for docs/perception.md (evaluation only, not a tasc dependency).

The textbook Open3D 0.16 grounding (Debian python3-open3d): depth -> point cloud, a 5 mm voxel
grid, the dominant plane by RANSAC (segment_plane), the points on the camera side of it (1 cm ..
60 cm above), DBSCAN (cluster_dbscan) on those, clusters of at least --min-points points counted
as objects. Prints one line per frame: name, median wall time and CPU time of the grounding
(cloud + plane + DBSCAN, not the file reading) over --repeat runs, number of clusters. Frames are
real captures (--captures DIR and frame names: <name>-depth.png, camera_params.json) or tasc scene
folders (--scene DIR, repeatable: scene.json, depth.png, truth masks/ or labels.png).

For scene folders with truth masks it also counts the objects each pipeline separates: a truth
object is separated when one segment covers its visible pixels with IoU >= 0.5. Open3D's segments
are its clusters carried back to the pixels (every above-plane pixel takes the cluster of its
nearest clustered voxel within eps; not timed); tasc's are the nodes of a build-graph output
folder given with --tasc-out SCENE_ID=DIR (its labels.png). --overlay-dir writes an overlay PNG
per frame. Run on one core for the comparison:

  OMP_NUM_THREADS=1 taskset -c 1 /usr/bin/python3 bench/open3d_plane_dbscan.py \\
      --captures ../shared/real-captures table_a table_b table_c table_d table_e
"""
import argparse
import glob
import json
import os
import statistics
import time

import cv2
import numpy as np
import open3d as o3d

IOU_SEPARATED = 0.5


def ground(depth_raw, K, depth_scale, args):
    h, w = depth_raw.shape
    intr = o3d.camera.PinholeCameraIntrinsic(w, h, K["fx"], K["fy"], K["cx"], K["cy"])
    img = o3d.geometry.Image(depth_raw)
    pcd = o3d.geometry.PointCloud.create_from_depth_image(img, intr, depth_scale=depth_scale,
                                                          depth_trunc=3.0,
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
    return pts[keep], labels, objects, np.array([a, b, c, d])


def pixel_labels(depth_raw, K, depth_scale, pts, labels, objects, plane, eps):
    """Open3D's clusters carried to the pixels: label image (0 = none, k + 1 = objects[k])."""
    h, w = depth_raw.shape
    out = np.zeros((h, w), np.int32)
    if not objects:
        return out
    v, u = np.nonzero(depth_raw > 0)
    z = depth_raw[v, u] / depth_scale
    p = np.stack([(u - K["cx"]) * z / K["fx"], (v - K["cy"]) * z / K["fy"], z], axis=1)
    height = p @ plane[:3] + plane[3]
    sel = (height > 0.01) & (height < 0.6) & (z <= 3.0)
    member = np.isin(labels, objects)
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts[member]))
    tree = o3d.geometry.KDTreeFlann(cloud)
    lab = labels[member]
    rank = {k: i + 1 for i, k in enumerate(objects)}
    for uu, vv, q in zip(u[sel], v[sel], p[sel]):
        n, idx, d2 = tree.search_knn_vector_3d(q, 1)
        if n and d2[0] <= eps * eps:
            out[vv, uu] = rank[int(lab[idx[0]])]
    return out


def separated(segments, truth, depth_raw):
    """Truth objects (name -> bool mask) that one segment covers with IoU >= IOU_SEPARATED."""
    found = []
    for name, mask in truth.items():
        visible = mask & (depth_raw > 0)
        if not visible.any():
            continue
        ids, counts = np.unique(segments[visible], return_counts=True)
        for sid, inter in zip(ids, counts):
            if sid == 0:
                continue
            union = visible.sum() + (segments == sid).sum() - inter
            if inter / union >= IOU_SEPARATED:
                found.append(name)
                break
    return found


def load_frames(args):
    frames = []  # (name, depth, K, depth_scale, truth masks or None, rgb path)
    if args.captures:
        cam = json.load(open(f"{args.captures}/camera_params.json"))
        K = {"fx": cam["fx"], "fy": cam["fy"], "cx": cam["x_offset"], "cy": cam["y_offset"]}
        for name in args.frames:
            depth = cv2.imread(f"{args.captures}/{name}-depth.png", cv2.IMREAD_UNCHANGED)
            frames.append((name, depth, K, 1000.0, None, f"{args.captures}/{name}-color.png"))
    for folder in args.scene or []:
        s = json.load(open(f"{folder}/scene.json"))
        cam = s["camera"]
        Km = np.array(cam["K"], float).reshape(3, 3)
        K = {"fx": Km[0, 0], "fy": Km[1, 1], "cx": Km[0, 2], "cy": Km[1, 2]}
        depth = cv2.imread(f"{folder}/depth.png", cv2.IMREAD_UNCHANGED)
        truth = {}
        for m in sorted(glob.glob(f"{folder}/masks/*.png")):
            truth[os.path.splitext(os.path.basename(m))[0]] = cv2.imread(m, cv2.IMREAD_UNCHANGED) > 0
        if os.path.exists(f"{folder}/labels.png") and "labels" in s:
            ids = cv2.imread(f"{folder}/labels.png", cv2.IMREAD_UNCHANGED)
            for i, name in s["labels"].items():
                truth[name] = ids == int(i)
        frames.append((s.get("id", os.path.basename(folder.rstrip("/"))), depth, K,
                       float(cam.get("depth_scale", 1000.0)), truth or None, f"{folder}/rgb.png"))
    return frames


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--captures")
    p.add_argument("--scene", action="append", help="tasc scene folder (repeatable)")
    p.add_argument("--tasc-out", action="append", default=[],
                   help="SCENE_ID=DIR: a build-graph output folder, to count tasc's separated objects")
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--voxel", type=float, default=0.005, help="voxel grid size, m (0 = full resolution)")
    p.add_argument("--eps", type=float, default=0.02)
    p.add_argument("--min-points", type=int, default=30)
    p.add_argument("--overlay-dir")
    p.add_argument("frames", nargs="*")
    args = p.parse_args()
    tasc_out = dict(t.split("=", 1) for t in args.tasc_out)
    for name, depth, K, scale, truth, rgb_path in load_frames(args):
        wall, cpu = [], []
        for _ in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            pts, labels, objects, plane = ground(depth, K, scale, args)
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        line = (f"{name} {depth.shape[1]}x{depth.shape[0]}: {1e3 * statistics.median(wall):.1f} ms"
                f" (CPU {1e3 * statistics.median(cpu):.1f} ms), {len(objects)} clusters")
        if truth:
            seg = pixel_labels(depth, K, scale, pts, labels, objects, plane, args.eps)
            line += f", separates {len(separated(seg, truth, depth))} of {len(truth)} objects"
            if name in tasc_out:
                ids = cv2.imread(f"{tasc_out[name]}/labels.png", cv2.IMREAD_UNCHANGED).astype(np.int32)
                line += (f"; tasc: {len(np.unique(ids[ids > 0]))} nodes, separates"
                         f" {len(separated(ids, truth, depth))}")
        print(line, flush=True)
        if args.overlay_dir:
            rgb = cv2.imread(rgb_path)
            u = np.round(pts[:, 0] / pts[:, 2] * K["fx"] + K["cx"]).astype(int)
            v = np.round(pts[:, 1] / pts[:, 2] * K["fy"] + K["cy"]).astype(int)
            rng = np.random.default_rng(0)
            for k in objects:
                m = labels == k
                colour = rng.integers(0, 255, 3)
                rgb[v[m], u[m]] = (0.5 * rgb[v[m], u[m]] + 0.5 * colour).astype(np.uint8)
                cv2.putText(rgb, str(k), (int(u[m].mean()), int(v[m].mean())), cv2.FONT_HERSHEY_SIMPLEX,
                            0.5, (255, 255, 255), 1)
            cv2.imwrite(f"{args.overlay_dir}/open3d-{name}.png", rgb)


if __name__ == "__main__":
    main()
