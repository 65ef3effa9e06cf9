#!/usr/bin/env python3
"""A straightforward numpy/scipy implementation of `atoll run`'s stages up to the paper's area.

This is the baseline of issue #8 ("at least 20 times faster than a straightforward numpy/scipy
implementation of the same stages"): the paper's stack written the way a competent Python
researcher would, vectorised per frame with numpy, scipy's cKDTree for the spacing, no numba, no
C extensions of our own, no Python loop over points. It reads the same scene folder as
`atoll run SCENE` and computes the same figures with the same arithmetic, so its numbers agree
with atoll's report.json up to float rounding (tests/numpy_baseline.rs checks that):

1. read     tracking JSON (json), camera_poses.txt (np.loadtxt), the PLY (np.fromfile with a
            structured dtype built from the header); masks are decoded in the vote loop, one per
            frame, with Pillow, as atoll does.
2. cameras  GES frames -> ENU: WGS 84 -> ECEF -> ENU at the mean camera position (atoll's
            unit-vector mean of latitude/longitude, height 0); rotation
            R_ecef->enu . Rotation.from_euler("XYZ", rotation, degrees=True); intrinsics from
            fovVertical at the render size, scaled to each mask's size.
3. align    Umeyama Sim(3) of the reconstructed camera centres onto the ENU centres, with atoll's
            robust refit (drop residuals > max(median + 3.5 * 1.4826 * MAD, 0.5 m), at most 20 %
            of the frames, at most 10 rounds; --no-robust-align for the plain fit); applied to the
            cloud (f64 arithmetic, stored as f32 like atoll) and to the poses.
4. vote     per frame: project every point with the aligned reconstruction pose (camera-to-world,
            OpenCV axes; u = floor(fx X/Z + cx), v = floor(fy Y/Z + cy), Z > 0.1 m), depths rounded
            up to float32, z-buffer minima per cell with np.minimum.at (or a sort and
            np.minimum.reduceat: --zmin sort), visible when z <= zmin (1 + slope s / f) + 2 m,
            voted when visible and the mask is set. Two passes share one projection, as in atoll:
            the paper's (per-pixel z-buffer, slope 0; island when votes >= 3) and atoll's own
            (cell side ceil(sqrt(4 / rho)) clamped to [1, 64], rho = in-frame points per pixel
            estimated on the same 1-in-ceil(N / 65536) sample atoll uses; slope 2; island when
            votes >= 3 and votes >= 0.5 visible).
5. grid     the paper's area on each island set: mean nearest-neighbour spacing of the points' xy
            (cKDTree, k = 2), s = max(2 mean, 0.05 m), grid anchored at the minimum x and y,
            area = occupied cells * s^2.

Prints per-stage wall times and the figures, then one JSON line:
{"stages_s": {...}, "total_s": ..., "area_paper_m2": ..., "area_atoll_rule_m2": ..., ...}
(area_atoll_rule_m2 is the paper's grid on atoll's island points: report.json's
estimates.paper_grid_on_atoll_points_m2; atoll's headline area_m2, the density-normalised count,
is not reproduced here).

Usage: python3 tools/numpy_baseline.py SCENE [--frames N] [--json] [--zmin {minimum_at,sort}]
Needs numpy, scipy and Pillow: python3 -m pip install numpy scipy pillow
"""

import argparse
import json
import math
import os
import re
import sys
import time

import numpy as np
from PIL import Image
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)

MIN_DEPTH_M = 0.1
DEPTH_TOLERANCE_M = 2.0
MIN_VOTES = 3
MIN_FRACTION = 0.5
ATOLL_SLOPE_TOLERANCE = 2.0
POINTS_PER_CELL = 4.0
MAX_CELL_PX = 64
AUTO_SAMPLE = 1 << 16
SPACING_FACTOR = 2.0
MIN_CELL_SIZE_M = 0.05
MIN_ISLAND_POINTS = 10


# ---------------------------------------------------------------------------------------------
# 1. read


def find_tracking(footage):
    """footage/tracking.json, or the only .json file in footage/ (as atoll run)."""
    path = os.path.join(footage, "tracking.json")
    if os.path.isfile(path):
        return path
    found = [f for f in os.listdir(footage) if f.lower().endswith(".json")]
    if len(found) != 1:
        sys.exit(f"{footage}: expected tracking.json or exactly one .json file")
    return os.path.join(footage, found[0])


PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}


def read_ply_xyz(path):
    """The vertex positions of a PLY file as float32 (N, 3): binary (either endianness) or ASCII,
    any scalar vertex properties; the vertex element must come first."""
    with open(path, "rb") as f:
        if f.readline().strip() != b"ply":
            sys.exit(f"{path}: not a PLY file")
        fmt, count, props, in_vertex, first = None, None, [], False, True
        while True:
            line = f.readline()
            if not line:
                sys.exit(f"{path}: no end_header")
            words = line.decode("ascii", "replace").split()
            if not words or words[0] in ("comment", "obj_info"):
                continue
            if words[0] == "end_header":
                break
            if words[0] == "format":
                fmt = words[1]
            elif words[0] == "element":
                in_vertex = words[1] == "vertex"
                if in_vertex:
                    if not first:
                        sys.exit(f"{path}: the vertex element must come first")
                    count = int(words[2])
                first = False
            elif words[0] == "property" and in_vertex:
                if words[1] == "list":
                    sys.exit(f"{path}: list properties on vertices are not supported")
                props.append((words[2], PLY_TYPES[words[1]]))
        offset = f.tell()
    if count is None:
        sys.exit(f"{path}: no vertex element")
    if fmt == "ascii":
        with open(path, "rb") as f:
            header_lines = f.read(offset).count(b"\n")
        table = np.loadtxt(path, skiprows=header_lines, max_rows=count, ndmin=2,
                           usecols=range(len(props)), dtype=np.float64)
        names = [n for n, _ in props]
        cols = [table[:, names.index(c)] for c in ("x", "y", "z")]
        return np.stack(cols, axis=1).astype(np.float32)
    order = {"binary_little_endian": "<", "binary_big_endian": ">"}.get(fmt)
    if order is None:
        sys.exit(f"{path}: unknown PLY format {fmt}")
    dtype = np.dtype([(n, order + t) for n, t in props])
    data = np.fromfile(path, dtype=dtype, count=count, offset=offset)
    if data.size != count:
        sys.exit(f"{path}: truncated ({data.size} of {count} vertices)")
    return np.stack([data["x"], data["y"], data["z"]], axis=1).astype(np.float32)


def natural_key(name):
    """Sort key that orders f2.png before f10.png (atoll's natural order)."""
    return [(0, int(t), "") if t.isdigit() else (1, 0, t.lower())
            for t in re.findall(r"\d+|\D+", name)]


def list_masks(folder):
    names = [n for n in os.listdir(folder)
             if n.lower().endswith(".png") and os.path.isfile(os.path.join(folder, n))]
    if not names:
        sys.exit(f"{folder}: no mask PNGs")
    return [os.path.join(folder, n) for n in sorted(names, key=natural_key)]


def read_mask(path):
    """Boolean (H, W) island mask: any non-zero colour channel (alpha ignored)."""
    img = Image.open(path)
    if img.mode == "P":
        img = img.convert("RGB")
    a = np.asarray(img)
    if a.ndim == 3:
        colours = {"LA": 1, "RGBA": 3}.get(img.mode, a.shape[2])
        return (a[:, :, :colours] != 0).any(axis=2)
    return a != 0


# ---------------------------------------------------------------------------------------------
# 2. cameras


def geodetic_to_ecef(lat_deg, lon_deg, h_m):
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    sl, cl = np.sin(lat), np.cos(lat)
    n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * sl * sl)
    return np.stack([(n + h_m) * cl * np.cos(lon),
                     (n + h_m) * cl * np.sin(lon),
                     (n * (1.0 - WGS84_E2) + h_m) * sl], axis=-1)


def ecef_to_enu_rotation(lat_deg, lon_deg):
    sl, cl = math.sin(math.radians(lat_deg)), math.cos(math.radians(lat_deg))
    so, co = math.sin(math.radians(lon_deg)), math.cos(math.radians(lon_deg))
    return np.array([[-so, co, 0.0],
                     [-sl * co, -sl * so, cl],
                     [cl * co, cl * so, sl]])


def mean_origin(lat_deg, lon_deg):
    """Mean camera position on the sphere (mean of unit vectors, as atoll), height 0."""
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    s = np.array([np.sum(np.cos(lat) * np.cos(lon)), np.sum(np.cos(lat) * np.sin(lon)),
                  np.sum(np.sin(lat))])
    norm = np.linalg.norm(s)
    if norm == 0.0:
        return 0.0, 0.0
    s = s / norm
    return math.degrees(math.asin(s[2])), math.degrees(math.atan2(s[1], s[0]))


def ges_cameras(tracking, n_frames):
    frames = tracking["cameraFrames"][:n_frames]
    lat = np.array([f["coordinate"]["latitude"] for f in frames], dtype=np.float64)
    lon = np.array([f["coordinate"]["longitude"] for f in frames], dtype=np.float64)
    alt = np.array([f["coordinate"]["altitude"] for f in frames], dtype=np.float64)
    euler = np.array([[f["rotation"]["x"], f["rotation"]["y"], f["rotation"]["z"]]
                      for f in frames], dtype=np.float64)
    fov = np.array([f["fovVertical"] for f in frames], dtype=np.float64)
    lat0, lon0 = mean_origin(lat, lon)
    to_enu = ecef_to_enu_rotation(lat0, lon0)
    origin_ecef = geodetic_to_ecef(lat0, lon0, 0.0)
    centres = (geodetic_to_ecef(lat, lon, alt) - origin_ecef) @ to_enu.T
    rotations = to_enu @ Rotation.from_euler("XYZ", euler, degrees=True).as_matrix()
    width, height = float(tracking["width"]), float(tracking["height"])
    fy = height / (2.0 * np.tan(np.radians(fov) / 2.0))
    intrinsics = [(f, f, width / 2.0, height / 2.0, width, height) for f in fy]
    return {"origin": (lat0, lon0), "centres": centres, "rotations": rotations,
            "intrinsics": intrinsics}


def scaled_intrinsics(k, mask_w, mask_h):
    fx, fy, cx, cy, w, h = k
    sx, sy = mask_w / w, mask_h / h
    return fx * sx, fy * sy, cx * sx, cy * sy


# ---------------------------------------------------------------------------------------------
# 3. align


def umeyama(x, y):
    """Scale c, rotation R, translation t with y ~ c R x + t (least squares, reflection guard)."""
    mx, my = x.mean(axis=0), y.mean(axis=0)
    dx, dy = x - mx, y - my
    var_x = np.mean(np.sum(dx * dx, axis=1))
    sigma = dy.T @ dx / len(x)
    u, d, vt = np.linalg.svd(sigma)
    s = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        s[2, 2] = -1.0
    r = u @ s @ vt
    c = np.trace(np.diag(d) @ s) / var_x
    return c, r, my - c * (r @ mx)


def robust_umeyama(x, y, robust=True, mads=3.5, floor_m=0.5, max_drop=0.2, rounds=10):
    """atoll's robust refit: drop frames whose residual is far out of line and refit."""
    n = len(x)
    keep = np.ones(n, dtype=bool)
    fit = umeyama(x, y)

    def residuals(f):
        c, r, t = f
        return np.linalg.norm(c * (x @ r.T) + t - y, axis=1)

    if robust:
        for _ in range(rounds):
            res = residuals(fit)
            med = np.median(res)
            mad = np.median(np.abs(res - med))
            threshold = max(med + mads * 1.4826 * mad, floor_m)
            worst = np.flatnonzero(res > threshold)
            worst = worst[np.argsort(-res[worst], kind="stable")][:min(int(max_drop * n), n - 3)]
            nxt = np.ones(n, dtype=bool)
            nxt[worst] = False
            if np.array_equal(nxt, keep):
                break
            keep = nxt
            fit = umeyama(x[keep], y[keep])
    return fit, keep, residuals(fit)


def nearest_rotation(m):
    if np.abs(m.T @ m - np.eye(3)).max() <= 1e-12 and np.linalg.det(m) > 0:
        return m
    u, _, vt = np.linalg.svd(m)
    s = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        s[2, 2] = -1.0
    return u @ s @ vt


def apply_sim3(c, r, t, pts):
    """c R p + t per point in float64 (columns, same operation order as atoll), as float32."""
    x, y, z = (pts[:, k].astype(np.float64) for k in range(3))
    out = np.empty_like(pts)
    for i in range(3):
        out[:, i] = (c * (r[i, 0] * x + r[i, 1] * y + r[i, 2] * z) + t[i]).astype(np.float32)
    return out


# ---------------------------------------------------------------------------------------------
# 4. vote


def depth_up_f32(z):
    """The smallest float32 >= each positive float64 depth."""
    zf = z.astype(np.float32)
    low = zf.astype(np.float64) < z
    zf[low] = np.nextafter(zf[low], np.float32(np.inf))
    return zf


def cell_minima(cell, depth, n_cells, method):
    """Minimum depth per cell (+inf where empty)."""
    zbuf = np.full(n_cells, np.inf, dtype=np.float32)
    if method == "minimum_at":
        np.minimum.at(zbuf, cell, depth)
    elif cell.size:
        order = np.argsort(cell, kind="stable")
        sc = cell[order]
        starts = np.flatnonzero(np.concatenate(([True], sc[1:] != sc[:-1])))
        zbuf[sc[starts]] = np.minimum.reduceat(depth[order], starts)
    return zbuf


def auto_side(inside, n_points, pixels):
    """atoll's auto z-buffer cell: about 4 in-frame points a cell, density from a 1-in-stride
    sample of the points."""
    stride = max(-(-n_points // AUTO_SAMPLE), 1)
    sample = inside[::stride]
    hits = int(np.count_nonzero(sample))
    if hits == 0 or sample.size == 0 or pixels == 0:
        return MAX_CELL_PX
    density = hits * n_points / sample.size / pixels
    side = math.ceil(math.sqrt(POINTS_PER_CELL / density))
    return int(min(max(side, 1), MAX_CELL_PX))


def vote(points, poses, intrinsics, mask_paths, zmin_method, timers):
    """Votes and visibility counts per point for the paper's pass and atoll's pass."""
    n = len(points)
    px, py, pz = (points[:, k].astype(np.float64) for k in range(3))
    counts = {name: (np.zeros(n, np.uint16), np.zeros(n, np.uint16))
              for name in ("paper", "atoll")}
    sides = []
    for (r, c), k, path in zip(poses, intrinsics, mask_paths):
        t0 = time.perf_counter()
        mask = read_mask(path)
        t1 = time.perf_counter()
        mh, mw = mask.shape
        fx, fy, cx, cy = scaled_intrinsics(k, mw, mh)
        dx, dy, dz = px - c[0], py - c[1], pz - c[2]
        z = r[0, 2] * dx + r[1, 2] * dy + r[2, 2] * dz
        x = r[0, 0] * dx + r[1, 0] * dy + r[2, 0] * dz
        y = r[0, 1] * dx + r[1, 1] * dy + r[2, 1] * dz
        with np.errstate(divide="ignore", invalid="ignore"):
            u = fx * x / z + cx
            v = fy * y / z + cy
        inside = (z > MIN_DEPTH_M) & (u >= 0) & (u < mw) & (v >= 0) & (v < mh)
        idx = np.flatnonzero(inside)
        ui = u[idx].astype(np.int64)
        vi = v[idx].astype(np.int64)
        depth = depth_up_f32(z[idx])
        depth64 = depth.astype(np.float64)
        on_island = mask[vi, ui]
        t2 = time.perf_counter()
        focal = min(abs(fx), abs(fy))
        for name, side, slope in (("paper", 1, 0.0),
                                  ("atoll", auto_side(inside, n, mw * mh),
                                   ATOLL_SLOPE_TOLERANCE)):
            ta = time.perf_counter()
            cols, rows = -(-mw // side), -(-mh // side)
            cell = (vi // side) * cols + ui // side
            zbuf = cell_minima(cell, depth, cols * rows, zmin_method)
            growth = 1.0 + slope * side / focal if focal > 0 else 1.0
            seen = depth64 <= zbuf[cell].astype(np.float64) * growth + DEPTH_TOLERANCE_M
            votes, visible = counts[name]
            visible[idx] += seen
            votes[idx] += seen & on_island
            timers[name] += time.perf_counter() - ta
            if name == "atoll":
                sides.append(side)
        timers["decode"] += t1 - t0
        timers["project"] += t2 - t1
    return counts, sides


# ---------------------------------------------------------------------------------------------
# 5. grid


def paper_area(xy):
    """The paper's grid area of island points' xy (metres): (area m², cell m, spacing m, cells)."""
    if len(xy) < MIN_ISLAND_POINTS:
        sys.exit(f"only {len(xy)} island points (at least {MIN_ISLAND_POINTS} are needed)")
    dist, _ = cKDTree(xy).query(xy, k=2, workers=-1)
    spacing = float(dist[:, 1].mean())
    s = max(SPACING_FACTOR * spacing, MIN_CELL_SIZE_M)
    lo = xy.min(axis=0)
    col = np.floor((xy[:, 0] - lo[0]) / s).astype(np.int64)
    row = np.floor((xy[:, 1] - lo[1]) / s).astype(np.int64)
    cells = np.unique((col << 32) | row).size
    return cells * s * s, s, spacing, int(cells)


# ---------------------------------------------------------------------------------------------


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene", help="scene folder with footage/, reconstruction/ and masks/")
    ap.add_argument("--frames", type=int, help="use only the first N frames (a subset)")
    ap.add_argument("--json", action="store_true", help="print only the JSON line")
    ap.add_argument("--zmin", choices=("minimum_at", "sort"), default="minimum_at",
                    help="z-buffer minima: np.minimum.at (default) or sort + minimum.reduceat")
    ap.add_argument("--no-robust-align", action="store_true", help="plain Umeyama fit")
    args = ap.parse_args()
    say = (lambda *a: None) if args.json else (lambda *a: print(*a, file=sys.stderr))

    stages = {}
    start = time.perf_counter()
    t = start
    with open(find_tracking(os.path.join(args.scene, "footage"))) as f:
        tracking = json.load(f)
    rec = os.path.join(args.scene, "reconstruction")
    poses = np.loadtxt(os.path.join(rec, "camera_poses.txt"), ndmin=2).reshape(-1, 4, 4)
    points = read_ply_xyz(os.path.join(rec, "pcd", "combined_pcd.ply"))
    masks = list_masks(os.path.join(args.scene, "masks"))
    total_frames = len(tracking["cameraFrames"])
    if not (total_frames == len(poses) == len(masks)):
        sys.exit(f"frame counts disagree: tracking {total_frames}, poses {len(poses)}, "
                 f"masks {len(masks)}")
    n_frames = total_frames if args.frames is None else max(3, min(args.frames, total_frames))
    poses, masks = poses[:n_frames], masks[:n_frames]
    stages["read"] = time.perf_counter() - t

    t = time.perf_counter()
    cams = ges_cameras(tracking, n_frames)
    stages["cameras"] = time.perf_counter() - t

    t = time.perf_counter()
    (c, r, tr), keep, res = robust_umeyama(poses[:, :3, 3], cams["centres"],
                                           robust=not args.no_robust_align)
    aligned = apply_sim3(c, r, tr, points)
    aligned_poses = [(r @ nearest_rotation(p[:3, :3]), c * (r @ p[:3, 3]) + tr) for p in poses]
    stages["align"] = time.perf_counter() - t

    t = time.perf_counter()
    timers = {"decode": 0.0, "project": 0.0, "paper": 0.0, "atoll": 0.0}
    counts, sides = vote(aligned, aligned_poses, cams["intrinsics"], masks, args.zmin, timers)
    votes_p, _ = counts["paper"]
    votes_a, visible_a = counts["atoll"]
    island_paper = votes_p >= MIN_VOTES
    island_atoll = (votes_a >= MIN_VOTES) & (votes_a >= MIN_FRACTION * visible_a)
    stages["vote"] = time.perf_counter() - t

    t = time.perf_counter()
    xy = aligned[:, :2].astype(np.float64)
    area_p, cell_p, spacing_p, cells_p = paper_area(xy[island_paper])
    area_a, _, _, _ = paper_area(xy[island_atoll])
    stages["grid"] = time.perf_counter() - t
    total = time.perf_counter() - start

    out = {
        "stages_s": stages,
        "vote_breakdown_s": {"mask_decode": timers["decode"], "project": timers["project"],
                             "zbuffer_paper": timers["paper"], "zbuffer_atoll": timers["atoll"]},
        "total_s": total,
        "area_paper_m2": area_p,
        "area_atoll_rule_m2": area_a,
        "cell_size_m": cell_p,
        "mean_spacing_m": spacing_p,
        "paper_occupied_cells": cells_p,
        "points": int(len(points)),
        "points_island_paper": int(np.count_nonzero(island_paper)),
        "points_island_atoll_rule": int(np.count_nonzero(island_atoll)),
        "frames": n_frames,
        "frames_total": total_frames,
        "subset": n_frames < total_frames,
        "alignment": {"scale": c, "frames_dropped": np.flatnonzero(~keep).tolist(),
                      "rmse_m": float(np.sqrt(np.mean(res[keep] ** 2)))},
        "origin": {"latitude": cams["origin"][0], "longitude": cams["origin"][1]},
        "zbuffer_cell_px_mean": float(np.mean(sides)) if sides else None,
        "zmin_method": args.zmin,
        "versions": {"python": sys.version.split()[0], "numpy": np.__version__,
                     "scipy": __import__("scipy").__version__,
                     "pillow": Image.__version__},
    }
    if out["subset"]:
        say(f"note: a subset, the first {n_frames} of {total_frames} frames")
    for name, s in stages.items():
        say(f"{name:8s} {s:9.3f} s")
    say(f"{'total':8s} {total:9.3f} s")
    say(f"paper area {area_p:.1f} m² ({out['points_island_paper']} island points), "
        f"paper grid on atoll-rule points {area_a:.1f} m² "
        f"({out['points_island_atoll_rule']} island points)")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
