#!/usr/bin/env python3
"""Independent check of `atoll compare` with shapely and pyproj (run by tests/compare.rs).

Input (argv[1], JSON): {"result": [[x, y], ...], "reference": [[x, y], ...]} in planar metres,
"step_m": boundary sample spacing, and "lonlat": [[lon, lat], ...] with "epsg": N to project.
Output (stdout, JSON): the comparison metrics computed with shapely, and "projected": the
lon/lat points projected to EPSG:N by pyproj.
"""
import json
import math
import sys

import shapely
from pyproj import Transformer
from shapely.geometry import Polygon


def samples(boundary, step):
    """Boundary points at most `step` apart: every segment cut into ceil(len/step) equal parts,
    both ends kept (the same rule as atoll's densify)."""
    pts = []
    coords = list(boundary.coords)
    for (ax, ay), (bx, by) in zip(coords, coords[1:]):
        n = max(1, math.ceil(math.hypot(bx - ax, by - ay) / step))
        for i in range(n):
            t = i / n
            pts.append((ax + t * (bx - ax), ay + t * (by - ay)))
        pts.append((bx, by))
    return pts


def main():
    data = json.load(open(sys.argv[1]))
    a = Polygon(data["result"])
    b = Polygon(data["reference"])
    step = data["step_m"]
    inter = a.intersection(b).area
    union = a.union(b).area
    fwd = [b_pt.distance(a.boundary) for b_pt in map(shapely.Point, samples(b.exterior, step))]
    bwd = [a_pt.distance(b.boundary) for a_pt in map(shapely.Point, samples(a.exterior, step))]
    srt = sorted(fwd)
    p95 = srt[max(1, math.ceil(0.95 * len(srt))) - 1]
    ca, cb = a.centroid, b.centroid
    t = Transformer.from_crs("EPSG:4326", "EPSG:%d" % data["epsg"], always_xy=True)
    out = {
        "area_result_m2": a.area,
        "area_reference_m2": b.area,
        "iou": inter / union,
        "symmetric_difference_m2": a.symmetric_difference(b).area,
        "hausdorff_m": max(max(fwd), max(bwd)),
        "hausdorff_vertices_m": a.hausdorff_distance(b),
        "boundary_offset_mean_m": sum(fwd) / len(fwd),
        "boundary_offset_p95_m": p95,
        "centroid_offset_m": math.hypot(ca.x - cb.x, ca.y - cb.y),
        "projected": [list(t.transform(lon, lat)) for lon, lat in data["lonlat"]],
    }
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
