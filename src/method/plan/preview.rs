//! The planned camera path as GeoJSON (RFC 7946: WGS 84 longitude, latitude, then altitude in
//! metres), for a preview in QGIS or any web map.

use super::OrbitPlan;
use geojson::{Feature, FeatureCollection, Geometry, JsonObject, JsonValue, Value};

fn properties(pairs: Vec<(&str, JsonValue)>) -> JsonObject {
    pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
}

/// A FeatureCollection with the camera path (a LineString through every frame's camera
/// position, in frame order, `[lon, lat, altitude_m]`), the first camera (a Point, `role:
/// "first camera"`) and the point of interest every camera looks at (a Point, `role: "poi"`).
///
/// ```
/// use atoll::method::plan::{plan_orbit, preview::path_geojson, PlanConfig, Site};
/// let site = Site { name: "Liberty Island".into(), latitude_deg: 40.6892,
///                   longitude_deg: -74.0445, extent_m: 500.0 };
/// let plan = plan_orbit(&site, &PlanConfig { frames: 8, ..PlanConfig::default() }).unwrap();
/// let fc = path_geojson(&plan);
/// assert_eq!(fc.features.len(), 3); // path, first camera, point of interest (lon/lat degrees)
/// ```
pub fn path_geojson(plan: &OrbitPlan) -> FeatureCollection {
    let line: Vec<Vec<f64>> = plan
        .frames
        .iter()
        .map(|f| {
            vec![
                f.position.longitude_deg,
                f.position.latitude_deg,
                f.position.height_m,
            ]
        })
        .collect();
    let mut features = vec![Feature {
        geometry: Some(Geometry::new(Value::LineString(line.clone()))),
        properties: Some(properties(vec![
            ("role", "camera path".into()),
            ("name", plan.site.name.clone().into()),
            ("frames", plan.frames.len().into()),
            ("radius_m", plan.radius_m.into()),
            ("altitude_m", plan.altitude_m.into()),
            ("view_tilt_deg", plan.view_tilt_deg.into()),
            ("fov_deg", plan.fov_deg.into()),
        ])),
        ..Feature::default()
    }];
    if let Some(first) = line.first() {
        features.push(Feature {
            geometry: Some(Geometry::new(Value::Point(first.clone()))),
            properties: Some(properties(vec![
                ("role", "first camera".into()),
                ("frame", 0.into()),
            ])),
            ..Feature::default()
        });
    }
    features.push(Feature {
        geometry: Some(Geometry::new(Value::Point(vec![
            plan.target.longitude_deg,
            plan.target.latitude_deg,
            plan.target.height_m,
        ]))),
        properties: Some(properties(vec![
            ("role", "poi".into()),
            ("name", plan.site.name.clone().into()),
            ("extent_m", plan.site.extent_m.into()),
        ])),
        ..Feature::default()
    });
    FeatureCollection {
        bbox: None,
        features,
        foreign_members: None,
    }
}
