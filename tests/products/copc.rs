//! `island.copc.laz` read back as its users read it: laspy's `CopcReader` (the COPC info VLR,
//! the octree's hierarchy, every point) against `island.laz`, point for point.

use super::clean_run;
use crate::common::external;

/// laspy reads the COPC octree: every point of island.laz, the same classes, colours and
/// compound CRS, and a query of the octree's root level gives a thinned subset.
#[test]
fn laspy_reads_the_copc_octree_with_the_points_of_the_laz() {
    let (_, out) = clean_run();
    let script = r#"
import json, sys
import laspy
import numpy as np
copc_path, laz_path = sys.argv[1], sys.argv[2]
with laspy.CopcReader.open(copc_path) as r:
    every = r.query()
    root = r.query(level=0)
    crs = r.header.parse_crs()
    header_count = r.header.point_count
laz = laspy.read(laz_path)
key = lambda p: np.lexsort((np.asarray(p.Z), np.asarray(p.Y), np.asarray(p.X)))
a = np.stack([np.asarray(every.x), np.asarray(every.y), np.asarray(every.z)], 1)[key(every)]
b = np.stack([np.asarray(laz.x), np.asarray(laz.y), np.asarray(laz.z)], 1)[key(laz)]
print(json.dumps({
    "points": int(len(every)),
    "header_count": int(header_count),
    "laz_points": int(len(laz.points)),
    "root_points": int(len(root)),
    "max_coordinate_diff_m": float(np.abs(a - b).max()) if len(a) == len(b) else None,
    "classes": sorted(set(int(c) for c in np.asarray(every.classification))),
    "laz_classes": sorted(set(int(c) for c in np.asarray(laz.classification))),
    "has_colour": bool(np.asarray(every.red).max() > 0),
    "crs": crs.to_wkt() if crs is not None else None,
}))
"#;
    let copc = out.join("island.copc.laz");
    let laz = out.join("island.laz");
    let args = ["-c", script, copc.to_str().unwrap(), laz.to_str().unwrap()];
    let Some(stdout) = external("python3", &args, "PyPI laspy[lazrs]") else {
        return;
    };
    let info: serde_json::Value = serde_json::from_str(stdout.trim()).expect("json");
    eprintln!("copc: {info}");
    let n = info["laz_points"].as_u64().unwrap();
    assert!(n > 1000, "{info}");
    assert_eq!(
        info["points"].as_u64(),
        Some(n),
        "every point in the octree"
    );
    assert_eq!(info["header_count"].as_u64(), Some(n));
    assert!(
        info["max_coordinate_diff_m"].as_f64().unwrap() < 1e-6,
        "{info}"
    );
    let root = info["root_points"].as_u64().unwrap();
    assert!(
        root > 0 && root < n,
        "the root level thins the cloud: {info}"
    );
    assert_eq!(info["classes"], info["laz_classes"]);
    assert_eq!(info["has_colour"], true);
    let crs = info["crs"].as_str().unwrap();
    assert!(
        crs.contains("UTM zone 18N") && crs.contains("EGM96"),
        "{crs}"
    );
}
