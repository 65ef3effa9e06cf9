//! Reading a `.esp`: raw JSON checked into an [`EspProject`], errors naming the JSON path.

use std::io::Read;

use super::*;

/// Reads a `.esp` project and checks it (see [`from_raw`]).
pub fn read_esp<R: Read>(r: R) -> Result<EspProject, EspError> {
    let raw: RawProject = serde_json::from_reader(r)?;
    from_raw(&raw)
}

fn child<'a>(
    parent: &'a RawAttribute,
    kind: &str,
    path: &str,
) -> Result<(&'a RawAttribute, String), EspError> {
    let here = format!("{path}/{kind}");
    parent
        .attributes
        .as_deref()
        .unwrap_or_default()
        .iter()
        .find(|a| a.kind == kind)
        .map(|a| (a, here.clone()))
        .ok_or(EspError::Missing { path: here })
}

fn check_relative(r: f64, path: &str) -> Result<f64, EspError> {
    const SLACK: f64 = 1e-9;
    if r.is_finite() && (-SLACK..=1.0 + SLACK).contains(&r) {
        Ok(r)
    } else {
        Err(EspError::OutOfRange {
            path: path.to_string(),
            value: r,
            min: 0.0,
            max: 1.0,
        })
    }
}

/// A leaf's track in physical units; `Ok(None)` when it holds neither a value nor keyframes.
fn track(attr: &RawAttribute, default: ValueRange, path: &str) -> Result<Option<Track>, EspError> {
    let v = attr.value.unwrap_or_default();
    if v.logarithmic == Some(true) {
        return Err(EspError::Invalid {
            path: format!("{path}/value"),
            reason: "a logarithmic scale is not supported; switch the attribute to linear".into(),
        });
    }
    let range = match (v.min_value_range, v.max_value_range) {
        (None, None) => default,
        (min, max) => ValueRange {
            min: min.unwrap_or(default.min),
            max: max.unwrap_or(default.max),
        },
    };
    if !(range.min.is_finite() && range.max.is_finite() && range.max > range.min) {
        return Err(EspError::Invalid {
            path: format!("{path}/value"),
            reason: format!(
                "value range [{}, {}] is empty or not finite",
                range.min, range.max
            ),
        });
    }
    let mut keyframes = Vec::new();
    for (i, k) in attr
        .keyframes
        .as_deref()
        .unwrap_or_default()
        .iter()
        .enumerate()
    {
        let kp = format!("{path}/keyframes[{i}]");
        let time = check_relative(k.time, &format!("{kp}.time"))?;
        let value = check_relative(k.value, &format!("{kp}.value"))?;
        if let Some(prev) = keyframes.last().map(|p: &Keyframe| p.time) {
            if time <= prev {
                return Err(EspError::Invalid {
                    path: format!("{kp}.time"),
                    reason: format!("keyframe times must increase ({time} after {prev})"),
                });
            }
        }
        keyframes.push(Keyframe {
            time,
            value: range.denormalise(value),
        });
    }
    let value = match (v.relative, keyframes.first()) {
        (Some(r), _) => range.denormalise(check_relative(r, &format!("{path}/value.relative"))?),
        (None, Some(k)) => k.value,
        (None, None) => return Ok(None),
    };
    Ok(Some(Track { value, keyframes }))
}

fn required(attr: &RawAttribute, range: ValueRange, path: &str) -> Result<Track, EspError> {
    track(attr, range, path)?.ok_or_else(|| EspError::Missing {
        path: format!("{path}/value.relative"),
    })
}

fn leaf_track(
    parent: &RawAttribute,
    kind: &str,
    range: ValueRange,
    path: &str,
) -> Result<Track, EspError> {
    let (a, p) = child(parent, kind, path)?;
    required(a, range, &p)
}

fn optional_track(
    parent: &RawAttribute,
    kind: &str,
    range: ValueRange,
    path: &str,
) -> Result<Option<Track>, EspError> {
    match child(parent, kind, path) {
        Ok((a, p)) => track(a, range, &p),
        Err(_) => Ok(None),
    }
}

fn poi_tracks(camera: &RawAttribute, path: &str) -> Result<Option<PoiTracks>, EspError> {
    let Ok((effect, ep)) = child(camera, "cameraTargetEffect", path) else {
        return Ok(None);
    };
    let unit = ValueRange { min: 0.0, max: 1.0 };
    let enabled = optional_track(effect, "enabled", unit, &ep)?.map(|t| t.value);
    if enabled == Some(0.0) {
        return Ok(None);
    }
    let Ok((poi, pp)) = child(effect, "poi", &ep) else {
        return Ok(None);
    };
    let lon = optional_track(poi, "longitudePOI", LONGITUDE_RANGE, &pp)?;
    let lat = optional_track(poi, "latitudePOI", LATITUDE_RANGE, &pp)?;
    let alt = optional_track(poi, "altitudePOI", ALTITUDE_RANGE, &pp)?;
    let (Some(longitude_deg), Some(latitude_deg), Some(altitude_m)) = (lon, lat, alt) else {
        // A target effect without a stated point (GES defaults) carries no usable target.
        return Ok(None);
    };
    let influence = optional_track(effect, "influence", unit, &ep)?.map_or(1.0, |t| t.value);
    Ok(Some(PoiTracks {
        longitude_deg,
        latitude_deg,
        altitude_m,
        influence,
    }))
}

/// Checks a raw project: positive size and frame rate, a whole non-negative duration, one scene
/// with a camera position (longitude, latitude, altitude), values within their ranges and
/// keyframe times increasing within [0, 1].
pub fn from_raw(raw: &RawProject) -> Result<EspProject, EspError> {
    let s = &raw.settings;
    if !(s.frame_rate > 0.0 && s.frame_rate.is_finite()) {
        return Err(EspError::Invalid {
            path: "settings.frameRate".into(),
            reason: format!("frame rate must be positive, not {}", s.frame_rate),
        });
    }
    let d = s.dimensions;
    if d.width == 0 || d.height == 0 {
        return Err(EspError::Invalid {
            path: "settings.dimensions".into(),
            reason: format!("render size {}x{} has a zero side", d.width, d.height),
        });
    }
    if !(s.duration >= 0.0 && s.duration.fract() == 0.0 && s.duration <= 1e7) {
        return Err(EspError::Invalid {
            path: "settings.duration".into(),
            reason: format!(
                "duration must be a whole number of frames, not {}",
                s.duration
            ),
        });
    }
    let scene = raw.scenes.first().ok_or(EspError::Missing {
        path: "scenes[0]".into(),
    })?;
    let root = RawAttribute {
        kind: String::new(),
        value: None,
        keyframes: None,
        in_timeline: None,
        attributes: Some(scene.attributes.clone()),
    };
    let (camera, cp) = child(&root, "cameraGroup", "scenes[0]")?;
    let (group, gp) = child(camera, "cameraPositionGroup", &cp)?;
    let (position, pp) = child(group, "position", &gp)?;
    let rot = child(camera, "cameraRotationGroup", &cp).ok();
    let lens = child(camera, "cameraLensGroup", &cp).ok();
    let camera_tracks = CameraTracks {
        longitude_deg: leaf_track(position, "longitude", LONGITUDE_RANGE, &pp)?,
        latitude_deg: leaf_track(position, "latitude", LATITUDE_RANGE, &pp)?,
        altitude_m: leaf_track(position, "altitude", ALTITUDE_RANGE, &pp)?,
        poi: poi_tracks(camera, &cp)?,
        pan_deg: match &rot {
            Some((r, rp)) => optional_track(r, "rotationX", PAN_RANGE, rp)?,
            None => None,
        },
        tilt_deg: match &rot {
            Some((r, rp)) => optional_track(r, "rotationY", TILT_RANGE, rp)?,
            None => None,
        },
        fov_deg: match &lens {
            Some((l, lp)) => optional_track(l, "fov", FOV_RANGE, lp)?,
            None => None,
        },
    };
    Ok(EspProject {
        model_version: raw.model_version,
        name: s.name.clone(),
        frame_rate: s.frame_rate,
        width: d.width,
        height: d.height,
        duration_frames: s.duration as u32,
        camera: camera_tracks,
    })
}
