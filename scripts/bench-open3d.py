#!/usr/bin/python3
"""Open3D peers of the benchmarks.

bingrasp-bench-render: casts the benchmark's rays with Open3D's RaycastingScene and prints
the median milliseconds per frame and the number of rays that hit; writes the hit distances
(float32 per ray, inf = miss) to SCENE.bin.t so the benchmark can check them against ours.
Usage: /usr/bin/python3 scripts/bench-open3d.py SCENE.bin REPEATS
SCENE.bin (written by bingrasp-bench-render, little-endian): int64 nv, nt, nr; then
float32 vertices (nv x 3, world, metres), uint32 triangles (nt x 3), float32 rays
(nr x 6: origin, unit direction).

bingrasp-bench-reproject: Open3D point-to-plane ICP on the same clouds as ours.
Usage: build/bin/bingrasp-bench-reproject --dump-clouds /tmp/clouds
       /usr/bin/python3 scripts/bench-open3d.py icp /tmp/clouds
(scripts/bench-reproject runs both.) Each pair (labelled frame, target frame) of the
benchmark's frames is registered from the given pose with
open3d.pipelines.registration.registration_icp (point-to-plane, the same points and normals:
our finest level, max correspondence distance 2 x that voxel, 30 iterations); printed per
pair: Open3D's CPU time, fitness, inlier RMSE and correction (relative to the given pose) next
to ours, and how far Open3D's pose is from ours; then the mean CPU times and their ratio.
Open3D's ICP uses one level (ours is coarse to fine) and all points per iteration (ours at
most max_iteration_points); its cast_rays is broken on this machine, its ICP is not.
"""
import math
import sys
import time

import numpy as np
import open3d as o3d


def load(path):
    a = np.loadtxt(path, dtype=np.float64).reshape(-1, 6)
    pc = o3d.geometry.PointCloud()
    pc.points = o3d.utility.Vector3dVector(a[:, :3])
    pc.normals = o3d.utility.Vector3dVector(a[:, 3:])
    return pc


def correction(given, refined):
    c = np.linalg.inv(given) @ refined
    angle = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(c[:3, :3]) - 1) / 2))))
    return np.linalg.norm(c[:3, 3]), angle


def icp_main(folder):
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    rows = [line.split() for line in open(folder + "/pairs.txt") if line.strip()]
    clouds = {}
    print("%-14s %8s %7s %7s %7s %7s %7s | %7s %7s %7s %7s | %8s %8s" %
          ("frame", "o3d_ms", "points", "fitness", "rms_mm", "corr_mm", "corr_dg",
           "our_ms", "rms_mm", "corr_mm", "corr_dg", "d_mm", "d_deg"))
    o3d_total = ours_total = 0.0
    for r in rows:
        lname, tname, our_ms, voxel = r[0], r[1], float(r[2]), float(r[3])
        our_corr_m, our_corr_deg, our_rms = float(r[4]), float(r[5]), float(r[6])
        given = np.array([float(x) for x in r[7:23]]).reshape(4, 4)
        ours = np.array([float(x) for x in r[23:39]]).reshape(4, 4)
        for n in (lname, tname):
            if n not in clouds:
                clouds[n] = load("%s/%s.xyzn" % (folder, n))
        est = o3d.pipelines.registration.TransformationEstimationPointToPlane()
        crit = o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=30)
        t0 = time.process_time()
        res = o3d.pipelines.registration.registration_icp(
            clouds[tname], clouds[lname], 2 * voxel, given, est, crit)
        ms = 1000 * (time.process_time() - t0)
        refined = np.asarray(res.transformation)
        cm, cd = correction(given, refined)
        dm, dd = correction(ours, refined)
        o3d_total += ms
        ours_total += our_ms
        print("%-14s %8.1f %7d %7.3f %7.2f %7.1f %7.2f | %7.1f %7.2f %7.1f %7.2f | %8.2f %8.3f" %
              (tname, ms, len(clouds[tname].points), res.fitness, 1000 * res.inlier_rmse,
               1000 * cm, cd, our_ms, 1000 * our_rms, 1000 * our_corr_m, our_corr_deg,
               1000 * dm, dd))
    n = max(1, len(rows))
    print("mean CPU ms per registration: Open3D %.1f (one level, all points), ours %.1f "
          "(coarse to fine): Open3D / ours = %.2fx" %
          (o3d_total / n, ours_total / n, o3d_total / max(1e-9, ours_total)))


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "icp":
        icp_main(sys.argv[2])
        return
    path, repeats = sys.argv[1], int(sys.argv[2])
    with open(path, "rb") as f:
        nv, nt, nr = np.frombuffer(f.read(24), dtype="<i8")
        vertices = np.frombuffer(f.read(int(nv) * 12), dtype="<f4").reshape(-1, 3)
        triangles = np.frombuffer(f.read(int(nt) * 12), dtype="<u4").reshape(-1, 3)
        rays = np.frombuffer(f.read(int(nr) * 24), dtype="<f4").reshape(-1, 6)
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.ascontiguousarray(vertices)),
                        o3d.core.Tensor(np.ascontiguousarray(triangles)))
    rays_t = o3d.core.Tensor(np.ascontiguousarray(rays))
    hits = scene.cast_rays(rays_t)  # warm-up: builds the BVH
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        hits = scene.cast_rays(rays_t)
        hits["t_hit"].numpy()  # make sure the result exists
        times.append((time.perf_counter() - t0) * 1000.0)
    t_hit = hits["t_hit"].numpy().astype("<f4")
    t_hit.tofile(path + ".t")
    hit_count = int(np.isfinite(t_hit).sum())
    print(f"open3d_ms={float(np.median(times)):.3f} hits={hit_count}")


if __name__ == "__main__":
    main()
