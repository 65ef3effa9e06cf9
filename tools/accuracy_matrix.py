#!/usr/bin/env python3
"""Accuracy matrix: atoll's figures on synthetic scenes over a range of conditions.

For every island outline and condition it writes a scene with `atoll synth`, measures it with
`atoll run` (defaults), compares the coastline with the outline the scene was made from
(`atoll compare`) and prints one Markdown table row: area error, whether the 95 % interval holds
the truth and its half-width, coastline IoU, mean boundary offset, Hausdorff distance and centroid
offset. The table in docs/method.md is this script's output.

    python3 tools/accuracy_matrix.py --atoll target/release/atoll --work /tmp/matrix \\
        [--size 1920x1080] [--frames 90] [--only realistic,clean] [--json matrix.json]

Conditions (CONDITIONS below): the error profiles, thinning and elevation; a wide orbit with and
without a 0.5 % depth-scale bias (the observed sea several metres low), a neighbouring island, a
mainland, piers and a beach shore (`atoll synth`'s options, docs/synthetic.md). The JSON rows also
give the observed sea (`sea_offset_m`), where the depth bias puts it (`expected_sea_shift_m`) and
the truth's pier area, neighbours and mainland.

Outlines: the two official ones in ../shared/reference (Liberty Island, Matiu / Somes Island),
or any given with --outline NAME=PATH, plus a long thin island (3 km x 250 m, rounded ends) that
the script writes itself. Only the Python standard library is used.
"""

import argparse
import json
import math
import pathlib
import subprocess
import sys
import time

# Each condition: (name, synth arguments, which islands it runs on: "all", "first" or an island's
# name).
CONDITIONS = [
    ("clean", ["--clean"], "all"),
    ("default", [], "all"),
    ("realistic", ["--profile", "realistic"], "all"),
    ("drift x2", ["--profile", "realistic", "--drift-deg", "0.16", "--drift-frac", "0.005",
                  "--chunk-scale", "0.008"], "all"),
    ("biased masks", ["--profile", "realistic", "--mask-bias", "3"], "all"),
    ("keep 1 %", ["--profile", "realistic", "--keep", "0.01"], "all"),
    ("keep 50 %", ["--profile", "realistic", "--keep", "0.5"], "first"),
    ("45 deg elevation", ["--profile", "realistic", "--tilt", "45"], "all"),
    # A wide orbit (2.5 km from the island) and the same with the reconstruction's depths 0.5 %
    # too long: the aligned sea comes out about 0.005 x 1500 m = 7.5 m low.
    ("wide orbit", ["--profile", "realistic", "--radius", "2000", "--altitude", "1500"], "first"),
    ("vertical error (wide orbit)", ["--profile", "realistic", "--radius", "2000",
                                     "--altitude", "1500", "--depth-bias", "0.005"], "first"),
    # The long island's own framing puts the cameras 2.3 km up: the sea about 11 m low.
    ("depth bias 0.5 %", ["--profile", "realistic", "--depth-bias", "0.005"], "long thin"),
    # A second island (the outline turned round) 300 m of water away, seen beyond the island in
    # about 40 % of the frames; and 1 km away, seen from the wide orbit.
    ("neighbour 300 m", ["--profile", "realistic", "--neighbour-distance", "300"], "first"),
    ("neighbour 1 km (wide orbit)", ["--profile", "realistic", "--neighbour-distance", "1000",
                                     "--radius", "2000", "--altitude", "1500"], "first"),
    # Mainland beyond a straight coast 600 m north of the island: a strip across the top of half
    # the frames, island in the masks.
    ("mainland 600 m", ["--profile", "realistic", "--mainland-distance", "600"], "first"),
    # Twelve piers 12 m wide, 20-50 m long: island in the masks, not in the truth (8 % of it):
    # what structures outside the official outline do.
    ("piers", ["--profile", "realistic", "--piers", "12", "--pier-width", "12"], "first"),
    # Piers in the official outline itself, as real harbour outlines draw them (the pier-rich
    # island the script writes: 10-15 m wide, 60-140 m long).
    ("realistic", ["--profile", "realistic"], "pier-rich"),
    ("drift x2", ["--profile", "realistic", "--drift-deg", "0.16", "--drift-frac", "0.005",
                  "--chunk-scale", "0.008"], "pier-rich"),
    ("vertical error", ["--profile", "realistic", "--depth-bias", "0.005"], "pier-rich"),
    # A beach: the land meets the water at height 0, no seawall.
    ("beach shore", ["--profile", "realistic", "--shore-height", "0"], "all"),
]


def pier_rich_island(path: pathlib.Path) -> None:
    """A 420 m x 260 m island with rounded corners and eleven straight piers 10-15 m wide and
    60-140 m long drawn into its outline, as harbour outlines draw them, in New York Harbor's
    latitude band (lon/lat, WGS 84)."""
    lat0, lon0 = 40.655, -74.035
    a, b, r = 210.0, 130.0, 40.0  # half sides and corner radius, metres
    body = []
    for cx, cy, k0 in ((a - r, b - r, 0), (-(a - r), b - r, 90), (-(a - r), -(b - r), 180),
                       ((a - r), -(b - r), 270)):
        for k in range(k0, k0 + 91, 10):
            t = math.radians(k)
            body.append((cx + r * math.cos(t), cy + r * math.sin(t)))
    # Piers on the long sides: (x along the side, side +1 north / -1 south, width, length).
    piers = [(-150, 1, 12, 90), (-70, 1, 10, 140), (20, 1, 15, 60), (110, 1, 12, 120),
             (-120, -1, 14, 100), (-20, -1, 10, 70), (80, -1, 12, 130), (150, -1, 15, 80)]
    # And on the short sides: (y along the side, side +1 east / -1 west, width, length).
    end_piers = [(-40, 1, 12, 110), (50, 1, 10, 60), (0, -1, 14, 90)]
    ring = []
    for p in body:
        ring.append(p)
    # Insert each pier into the ring as a rectangle on the straight part of its side.
    def insert(points, make):
        out = []
        for i, p in enumerate(points):
            out.append(p)
            q = points[(i + 1) % len(points)]
            out.extend(make(p, q))
        return out
    def long_side(p, q):
        extra = []
        for x, side, w, length in piers:
            if abs(p[1] - side * b) < 1e-6 and abs(q[1] - side * b) < 1e-6 \
                    and min(p[0], q[0]) < x - w / 2 and x + w / 2 < max(p[0], q[0]):
                xs = [x - w / 2, x + w / 2] if q[0] > p[0] else [x + w / 2, x - w / 2]
                y0, y1 = side * b, side * (b + length)
                extra.append((xs, [(xs[0], y0), (xs[0], y1), (xs[1], y1), (xs[1], y0)]))
        extra.sort(key=lambda e: e[0][0] if q[0] > p[0] else -e[0][0])
        return [pt for _, pts in extra for pt in pts]
    def short_side(p, q):
        extra = []
        for y, side, w, length in end_piers:
            if abs(p[0] - side * a) < 1e-6 and abs(q[0] - side * a) < 1e-6 \
                    and min(p[1], q[1]) < y - w / 2 and y + w / 2 < max(p[1], q[1]):
                ys = [y - w / 2, y + w / 2] if q[1] > p[1] else [y + w / 2, y - w / 2]
                x0, x1 = side * a, side * (a + length)
                extra.append((ys, [(x0, ys[0]), (x1, ys[0]), (x1, ys[1]), (x0, ys[1])]))
        extra.sort(key=lambda e: e[0][0] if q[1] > p[1] else -e[0][0])
        return [pt for _, pts in extra for pt in pts]
    ring = insert(insert(ring, long_side), short_side)
    m_lat = 111_132.954 - 559.822 * math.cos(2 * math.radians(lat0))
    m_lon = 111_412.84 * math.cos(math.radians(lat0))
    coords = [[lon0 + x / m_lon, lat0 + y / m_lat] for x, y in ring]
    coords.append(coords[0])
    if signed_area(coords) < 0:
        coords.reverse()
    feature = {
        "type": "Feature",
        "properties": {"name": "Pier-rich island (420 m x 260 m, 11 piers)"},
        "geometry": {"type": "Polygon", "coordinates": [coords]},
    }
    path.write_text(json.dumps(feature))


def long_thin_island(path: pathlib.Path) -> None:
    """A 3 km x 250 m island with rounded ends, its axis 30 degrees east of north, in the East
    River's latitude band (lon/lat, WGS 84)."""
    lat0, lon0 = 40.762, -73.950
    half_len, half_w = 1375.0, 125.0
    az = math.radians(30.0)
    pts = []
    for k in range(0, 181, 6):  # north cap
        a = math.radians(k)
        pts.append((half_w * math.cos(a), half_len + half_w * math.sin(a)))
    for k in range(180, 361, 6):  # south cap
        a = math.radians(k)
        pts.append((half_w * math.cos(a), -half_len + half_w * math.sin(a)))
    m_lat = 111_132.954 - 559.822 * math.cos(2 * math.radians(lat0))
    m_lon = 111_412.84 * math.cos(math.radians(lat0))
    ring = []
    for x, y in pts:
        e = x * math.cos(az) + y * math.sin(az)
        n = -x * math.sin(az) + y * math.cos(az)
        ring.append([lon0 + e / m_lon, lat0 + n / m_lat])
    ring.append(ring[0])
    if signed_area(ring) < 0:  # RFC 7946: exterior rings counter-clockwise
        ring.reverse()
    feature = {
        "type": "Feature",
        "properties": {"name": "Long thin island (3 km x 250 m)"},
        "geometry": {"type": "Polygon", "coordinates": [ring]},
    }
    path.write_text(json.dumps(feature))


def signed_area(ring):
    return 0.5 * sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(ring, ring[1:]))


def run(cmd, log):
    t = time.time()
    r = subprocess.run(cmd, capture_output=True, text=True)
    log.write(f"$ {' '.join(map(str, cmd))}\n{r.stdout}{r.stderr}(exit {r.returncode}, "
              f"{time.time() - t:.1f} s)\n")
    log.flush()
    return r


def scene_row(atoll, work, island, outline, cond, args, size, frames, log, run_args=(), tag=""):
    slug = f"{island}-{cond}".replace(" ", "_").replace("/", "_").replace("%", "pc")
    scene = work / slug
    synth = [atoll, "-q", "synth", outline, "--out", scene, "--force", "--size", size,
             "--frames", str(frames), *args]
    stamp = scene / "matrix_synth_args.json"
    wanted = json.dumps([str(a) for a in synth[1:]])
    # A scene made by the same arguments is reused (synth is deterministic), so a new atoll can be
    # measured on the same scenes without rendering them again.
    if not (stamp.is_file() and stamp.read_text() == wanted):
        r = run(synth, log)
        if r.returncode != 0:
            return {"island": island, "condition": cond, "error": "synth: " + r.stderr.strip()}
        stamp.write_text(wanted)
    out = scene / f"out{tag}"
    r = run([atoll, "-q", "run", scene, "--out", out, "--force", *run_args], log)
    if r.returncode != 0:
        return {"island": island, "condition": cond, "error": "run: " + r.stderr.strip()}
    r = run([atoll, "-q", "compare", out, outline, "--out", scene / f"cmp{tag}", "--force"], log)
    # A coastline that cannot be compared still has its area measured.
    compare_error = "compare: " + r.stderr.strip() if r.returncode != 0 else None
    truth = json.loads((scene / "truth.json").read_text())
    report = json.loads((out / "report.json").read_text())
    cmp = {} if compare_error else json.loads(
        (scene / f"cmp{tag}" / "comparison.json").read_text())
    true_m2 = truth["areas"]["outline_geodesic_area_m2"]
    lo, hi = report["area_interval_m2"]
    area = report["area_m2"]
    return {
        "island": island,
        "condition": cond,
        "points": report["robust"].get("points") if isinstance(report.get("robust"), dict)
        else None,
        "area_m2": area,
        "true_area_m2": true_m2,
        "area_error": area / true_m2 - 1.0,
        "area_paper_error": report["area_paper_m2"] / true_m2 - 1.0,
        "area_points_error": report["area_points_m2"] / true_m2 - 1.0
        if "area_points_m2" in report else None,
        "interval_m2": [lo, hi],
        "interval_holds": lo <= true_m2 <= hi,
        "interval_half_width": 0.5 * (hi - lo) / area,
        "iou": cmp.get("iou"),
        "boundary_offset_mean_m": cmp.get("boundary_offset_mean_m"),
        "hausdorff_m": cmp.get("hausdorff_m"),
        "centroid_offset_m": cmp.get("centroid_offset_m"),
        "compare_error": compare_error,
        "alignment_rmse_m": report["alignment"]["rmse_m"],
        # The observed sea surface (the products' datum) against the true sea at 0 m, and where a
        # depth bias puts the reconstruction's sea.
        "sea_offset_m": report.get("products", {}).get("height_datum_offset_m"),
        "expected_sea_shift_m": truth.get("depth_bias_sea_shift_m"),
        "pier_area_m2": truth["areas"]["pier_area_cells_m2"],
        "neighbours": truth.get("neighbours", []),
        "mainland": truth.get("mainland"),
    }


def markdown(rows):
    head = ("| island | condition | area error | points estimate | paper rule "
            "| 95 % interval holds (half-width) | IoU | mean offset | Hausdorff | centroid |\n"
            "|---|---|---|---|---|---|---|---|---|---|")
    lines = [head]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['island']} | {r['condition']} | failed: {r['error'][:80]} "
                         "| | | | | | | |")
            continue
        pe = r.get("area_points_error")
        points = "" if pe is None else f"{100 * pe:+.2f} %"
        if r.get("compare_error"):
            shape = "| compare failed (matrix.log) | | | "
        else:
            shape = (f"| {r['iou']:.3f} | {r['boundary_offset_mean_m']:.2f} m "
                     f"| {r['hausdorff_m']:.1f} m | {r['centroid_offset_m']:.2f} m ")
        lines.append(
            f"| {r['island']} | {r['condition']} | {100 * r['area_error']:+.2f} % "
            f"| {points} "
            f"| {100 * r['area_paper_error']:+.1f} % "
            f"| {'yes' if r['interval_holds'] else 'no'} ({100 * r['interval_half_width']:.1f} %) "
            f"{shape}|")
    ok = [r for r in rows if "error" not in r]
    noisy = [r for r in ok if r["condition"] != "clean"]
    if noisy:
        errs = [abs(r["area_error"]) for r in noisy]
        held = sum(r["interval_holds"] for r in ok)
        widths = sorted(r["interval_half_width"] for r in ok)
        lines.append("")
        lines.append(
            f"Noisy scenes: mean |area error| {100 * sum(errs) / len(errs):.2f} %, worst "
            f"{100 * max(errs):.2f} %; the interval holds the truth in {held} of {len(ok)} "
            f"scenes, median half-width {100 * widths[len(widths) // 2]:.1f} %.")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--atoll", default="target/release/atoll")
    ap.add_argument("--work", required=True, help="folder for the scenes (large)")
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--frames", type=int, default=90)
    ap.add_argument("--only", help="comma-separated condition names")
    ap.add_argument("--islands", help="comma-separated island names")
    ap.add_argument("--outline", action="append", default=[], help="NAME=PATH (repeatable)")
    ap.add_argument("--json", help="also write the rows as JSON here")
    ap.add_argument("--run-args", default="", help="extra arguments of atoll run (one string)")
    ap.add_argument("--tag", default="", help="suffix of the run and comparison folders")
    a = ap.parse_args()
    work = pathlib.Path(a.work)
    work.mkdir(parents=True, exist_ok=True)
    ref = pathlib.Path(__file__).resolve().parent.parent.parent / "shared" / "reference"
    outlines = {}
    if a.outline:
        for spec in a.outline:
            name, _, path = spec.partition("=")
            outlines[name] = pathlib.Path(path)
    else:
        outlines["Liberty"] = ref / "liberty_nybb16a.geojson"
        outlines["Matiu/Somes"] = ref / "somes_linz_topo50.geojson"
        thin = work / "long_thin.geojson"
        long_thin_island(thin)
        outlines["long thin"] = thin
        # Only for the conditions that name it.
        piers = work / "pier_rich.geojson"
        pier_rich_island(piers)
        outlines["pier-rich"] = piers
    if a.islands:
        keep = set(a.islands.split(","))
        outlines = {k: v for k, v in outlines.items() if k in keep}
    only = set(a.only.split(",")) if a.only else None
    rows = []
    with open(work / "matrix.log", "a") as log:
        for cond, args, which in CONDITIONS:
            if only and cond not in only:
                continue
            for i, (island, outline) in enumerate(outlines.items()):
                named_only = island == "pier-rich"
                if (which == "first" and i > 0) or which not in ("all", "first", island) \
                        or (named_only and which != island):
                    continue
                row = scene_row(a.atoll, work, island, outline, cond, args, a.size, a.frames, log,
                                a.run_args.split(), a.tag)
                rows.append(row)
                print(json.dumps(row), file=sys.stderr, flush=True)
    if a.json:
        pathlib.Path(a.json).write_text(json.dumps(rows, indent=1))
    print(markdown(rows))


if __name__ == "__main__":
    main()
