"""Independent check of atoll's coastline.geojson with shapely and pyproj.

Usage: python3 check_coastline.py COASTLINE.geojson OUTLINE.geojson
Prints one JSON object: the IoU of the two outlines (computed in the UTM zone of the outline's
centroid), and the geodesic area and perimeter of the coastline on WGS 84 (pyproj.Geod).
"""
import json
import sys
import warnings

from pyproj import CRS, Geod, Transformer
from shapely.geometry import shape
from shapely.ops import transform, unary_union


def load(path):
    with open(path, encoding="utf-8") as f:
        gj = json.load(f)
    feats = gj["features"] if gj.get("type") == "FeatureCollection" else [gj]
    return unary_union([shape(f["geometry"] if "geometry" in f else f) for f in feats])


def main():
    warnings.simplefilter("ignore", DeprecationWarning)
    coast, outline = load(sys.argv[1]), load(sys.argv[2])
    lon, lat = outline.centroid.x, outline.centroid.y
    zone = int((lon + 180) // 6) + 1
    epsg = (32600 if lat >= 0 else 32700) + zone
    to_utm = Transformer.from_crs(CRS.from_epsg(4326), CRS.from_epsg(epsg), always_xy=True).transform
    a, b = transform(to_utm, coast), transform(to_utm, outline)
    iou = a.intersection(b).area / a.union(b).area
    area, perimeter = 0.0, 0.0
    geod = Geod(ellps="WGS84")
    polys = coast.geoms if coast.geom_type == "MultiPolygon" else [coast]
    for p in polys:
        ar, pe = geod.geometry_area_perimeter(p)
        area += abs(ar)
        perimeter += pe
    print(json.dumps({"iou": iou, "epsg": epsg, "valid": coast.is_valid,
                      "geodesic_area_m2": area, "geodesic_perimeter_m": perimeter}))


if __name__ == "__main__":
    main()
