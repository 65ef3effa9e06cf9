"""Reads a LAS/LAZ file with laspy (lazrs backend) and pyproj, and prints what a user sees as JSON:
version, point format, counts (64-bit and the raw legacy fields), creation date, VLRs, the CRS,
the class counts and the bounding box. Used by tests/products.rs."""
import json
import struct
import sys

import laspy
import numpy as np

path = sys.argv[1]
with open(path, "rb") as f:
    raw = f.read(131)
legacy_count, *legacy_by_return = struct.unpack("<I5I", raw[107:131])
las = laspy.read(path)
h = las.header
crs = h.parse_crs()
classes, counts = np.unique(np.asarray(las.classification), return_counts=True)
out = {
    "version": str(h.version),
    "point_format": h.point_format.id,
    "point_count": int(h.point_count),
    "points_read": len(las.points),
    "legacy_point_count": legacy_count,
    "legacy_by_return": legacy_by_return,
    "creation_date": h.creation_date.isoformat() if h.creation_date else None,
    "vlrs": [
        {"user_id": v.user_id, "record_id": v.record_id, "description": v.description}
        for v in h.vlrs
    ],
    "crs_is_compound": bool(crs.is_compound) if crs else None,
    "crs_horizontal_epsg": (crs.sub_crs_list[0] if crs.is_compound else crs).to_epsg() if crs else None,
    "crs_vertical_name": crs.sub_crs_list[1].name if crs is not None and crs.is_compound else None,
    "crs_vertical_epsg": crs.sub_crs_list[1].to_epsg() if crs is not None and crs.is_compound else None,
    "classes": {str(int(c)): int(n) for c, n in zip(classes, counts)},
    "mins": [float(v) for v in h.mins],
    "maxs": [float(v) for v in h.maxs],
}
for v in h.vlrs:
    if v.user_id == "atoll" and v.record_id == 1:
        out["vertical_vlr"] = json.loads(bytes(v.record_data).decode())
print(json.dumps(out))
