use super::*;
use crate::method::plan::{plan_orbit, PlanConfig, Site};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn plan(frames: usize) -> OrbitPlan {
    let site = Site {
        name: "Matiu / Somes Island".into(),
        latitude_deg: -41.2583,
        longitude_deg: 174.8676,
        extent_m: 900.0,
    };
    plan_orbit(
        &site,
        &PlanConfig {
            frames,
            ..PlanConfig::default()
        },
    )
    .unwrap()
}

fn json(project: &EspProject) -> serde_json::Value {
    let mut b = Vec::new();
    write_esp(&mut b, project).unwrap();
    serde_json::from_slice(&b).unwrap()
}

#[test]
fn normalisation_round_trips() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for range in [
        LONGITUDE_RANGE,
        LATITUDE_RANGE,
        ALTITUDE_RANGE,
        PAN_RANGE,
        TILT_RANGE,
        FOV_RANGE,
    ] {
        assert_eq!(range.normalise(range.min), 0.0);
        assert_eq!(range.normalise(range.max), 1.0);
        for _ in 0..1000 {
            let x = rng.gen_range(range.min..range.max);
            let r = range.normalise(x);
            assert!((0.0..=1.0).contains(&r));
            let tol = 1e-15 * range.max.abs().max(range.min.abs()) * 4.0;
            assert!((range.denormalise(r) - x).abs() <= tol, "{x} {r}");
        }
    }
    // Altitude: sub-millimetre at island heights despite the 65,000 km span.
    let r = ALTITUDE_RANGE.normalise(123.456);
    assert!((ALTITUDE_RANGE.denormalise(r) - 123.456).abs() < 1e-6);
}

#[test]
fn written_project_has_the_real_layout() {
    let p = plan(5);
    let v = json(&EspProject::from_plan(&p));
    assert_eq!(v["modelVersion"], 18);
    assert_eq!(v["settings"]["duration"], 4.0);
    assert_eq!(v["settings"]["timeFormat"], "frames");
    assert_eq!(v["settings"]["dimensions"]["width"], 1920);
    assert_eq!(v["playbackManager"]["range"]["end"], 4.0);
    let cam = &v["scenes"][0]["attributes"][0];
    assert_eq!(cam["type"], "cameraGroup");
    let pos = &cam["attributes"][0]["attributes"][0];
    assert_eq!(pos["type"], "position");
    let lon = &pos["attributes"][0];
    assert_eq!(lon["type"], "longitude");
    let kfs = lon["keyframes"].as_array().unwrap();
    assert_eq!(kfs.len(), 5);
    assert_eq!(kfs[4]["time"], 1.0);
    assert_eq!(kfs[1]["transitionIn"]["type"], "linear");
    let r = kfs[2]["value"].as_f64().unwrap();
    assert!((LONGITUDE_RANGE.denormalise(r) - p.frames[2].position.longitude_deg).abs() < 1e-12);
    let alt = &pos["attributes"][2]["value"];
    assert_eq!(alt["minValueRange"], -500.0);
    assert_eq!(alt["maxValueRange"], 65_117_481.0);
    let target = &cam["attributes"][1];
    assert_eq!(target["type"], "cameraTargetEffect");
    assert_eq!(target["attributes"][0]["value"]["relative"], 1.0);
    assert_eq!(
        target["attributes"][1]["attributes"][0]["type"],
        "longitudePOI"
    );
    assert_eq!(target["attributes"][2]["type"], "influence");
    assert_eq!(cam["attributes"][3]["attributes"][0]["type"], "fov");
}

#[test]
fn read_back_gives_every_planned_frame() {
    let p = plan(30);
    let mut b = Vec::new();
    write_esp(&mut b, &EspProject::from_plan(&p)).unwrap();
    let e = read_esp(b.as_slice()).unwrap();
    assert_eq!(e.rendered_frames(), 30);
    assert_eq!(e.frame_rate, 30.0);
    for (i, f) in p.frames.iter().enumerate() {
        let g = e.frame(i);
        assert!((g.position.latitude_deg - f.position.latitude_deg).abs() < 1e-12);
        assert!((g.position.longitude_deg - f.position.longitude_deg).abs() < 1e-12);
        assert!((g.position.height_m - f.position.height_m).abs() < 1e-6);
        assert!((g.pan_deg.unwrap() - f.pan_deg).abs() < 1e-9);
        assert!((g.tilt_deg.unwrap() - f.tilt_deg).abs() < 1e-9);
        assert!((g.fov_deg.unwrap() - 40.0).abs() < 1e-12);
        let poi = g.poi.unwrap();
        assert!((poi.latitude_deg + 41.2583).abs() < 1e-12);
        assert!(poi.height_m.abs() < 1e-6);
    }
    assert_eq!(e.camera.poi.unwrap().influence, 1.0);
}

fn edit(v: &mut serde_json::Value, f: impl FnOnce(&mut serde_json::Value)) -> EspError {
    f(v);
    read_esp(serde_json::to_vec(v).unwrap().as_slice()).unwrap_err()
}

#[test]
fn errors_name_the_json_path() {
    let base = json(&EspProject::from_plan(&plan(4)));
    let lon = "/scenes/0/attributes/0/attributes/0/attributes/0/attributes/0";
    let e = edit(&mut base.clone(), |v| {
        *v.pointer_mut(&format!("{lon}/keyframes/2/value")).unwrap() = "east".into();
    });
    assert!(matches!(e, EspError::Json(_)), "{e}");
    let e = edit(&mut base.clone(), |v| {
        *v.pointer_mut(&format!("{lon}/keyframes/2/value")).unwrap() = 1.5.into();
    });
    assert_eq!(
        e.to_string(),
        "scenes[0]/cameraGroup/cameraPositionGroup/position/longitude/keyframes[2].value: \
         1.5 is outside [0, 1]"
    );
    let e = edit(&mut base.clone(), |v| {
        *v.pointer_mut(&format!("{lon}/keyframes/2/time")).unwrap() = 0.1.into();
    });
    assert!(
        e.to_string()
            .contains("keyframes[2].time: keyframe times must increase"),
        "{e}"
    );
    let e = edit(&mut base.clone(), |v| {
        *v.pointer_mut(&format!("{lon}/type")).unwrap() = "lng".into();
    });
    assert!(matches!(&e, EspError::Missing { path } if path.ends_with("position/longitude")));
    let e = edit(&mut base.clone(), |v| {
        *v.pointer_mut("/settings/frameRate").unwrap() = 0.into();
    });
    assert!(e.to_string().starts_with("settings.frameRate"), "{e}");
    let e = edit(&mut base.clone(), |v| {
        *v.pointer_mut("/settings/duration").unwrap() = 2.5.into();
    });
    assert!(e.to_string().starts_with("settings.duration"), "{e}");
    let e = edit(&mut base.clone(), |v| {
        v["scenes"] = serde_json::json!([]);
    });
    assert!(matches!(&e, EspError::Missing { path } if path == "scenes[0]"));
    // A logarithmic scale is known for altitudes only.
    let lon = "/scenes/0/attributes/0/attributes/0/attributes/0/attributes/0/value";
    let e = edit(&mut base.clone(), |v| {
        v.pointer_mut(lon).unwrap()["logarithmic"] = true.into();
    });
    assert!(e.to_string().contains("only known for altitudes"), "{e}");
    assert!(read_esp(&b"{not json"[..]).is_err());
}

#[test]
fn reads_a_generator_shaped_project_with_defaults() {
    // A hand-written minimal project as public generators write it: no explicit ranges on
    // longitude and latitude, a POI with one keyframe, default rotation and lens values.
    let text = r#"{"modelVersion":16,"settings":{"name":"x","frameRate":30,
      "dimensions":{"width":1280,"height":720},"duration":2,"timeFormat":"frames"},
      "scenes":[{"duration":2,"attributes":[{"type":"cameraGroup","attributes":[
        {"type":"cameraPositionGroup","attributes":[{"type":"position","attributes":[
          {"type":"longitude","value":{"relative":0.5},"keyframes":[
             {"time":0,"value":0.5},{"time":1,"value":0.75}]},
          {"type":"latitude","value":{"relative":0.75}},
          {"type":"altitude","value":{"minValueRange":-500,"maxValueRange":65117481,
             "relative":0.00001}}]}]},
        {"type":"cameraTargetEffect","attributes":[{"type":"enabled","value":{}},
          {"type":"poi","attributes":[
            {"type":"longitudePOI","value":{"relative":0.5},"keyframes":[{"time":0,"value":0.5}]},
            {"type":"latitudePOI","value":{"relative":0.75}},
            {"type":"altitudePOI","value":{}}]},
          {"type":"influence","value":{}}]},
        {"type":"cameraRotationGroup","attributes":[{"type":"rotationX","value":{}}]}]}]}]}"#;
    let e = read_esp(text.as_bytes()).unwrap();
    assert_eq!(e.rendered_frames(), 3);
    assert_eq!(e.frame(1).position.longitude_deg, 45.0);
    assert_eq!(e.frame(2).position.latitude_deg, 45.0);
    assert!((e.frame(0).position.height_m - (-500.0 + 1e-5 * 65_117_981.0)).abs() < 1e-6);
    // The POI's altitude is GES's default (unknown): no usable target.
    assert!(e.camera.poi.is_none());
    assert!(e.camera.pan_deg.is_none() && e.camera.fov_deg.is_none());
}

#[test]
fn track_interpolation_is_exact_at_keyframes() {
    let t = Track {
        value: 0.0,
        keyframes: vec![
            Keyframe {
                time: 0.0,
                value: 1.0,
            },
            Keyframe {
                time: 0.5,
                value: 3.0,
            },
            Keyframe {
                time: 1.0,
                value: -1.0,
            },
        ],
        interpolation: Interpolation::Linear,
    };
    assert_eq!(t.value_at(-1.0), 1.0);
    assert_eq!(t.value_at(0.5), 3.0);
    assert_eq!(t.value_at(0.75), 1.0);
    assert_eq!(t.value_at(2.0), -1.0);
    assert_eq!(Track::constant(7.0).value_at(0.3), 7.0);
}

/// A project as Google Earth Studio 2020 saved it (modelVersion 16, hand-written from the facts
/// in the module doc): a logarithmic scene, altitude range [1, 65117481] m, a zoom from 1,000 km
/// down to about 240 m in two keyframes.
fn logarithmic_project(logarithmic: bool) -> String {
    // s = (x − 1)/(65117481 − 1))^(1/15): 1,000 km → 0.83356…, 242 m → 0.43450.
    let s_high = ((1.0e6 - 1.0) / 65_117_480.0_f64).powf(1.0 / 15.0);
    format!(
        r#"{{"modelVersion":16,"settings":{{"name":"zoom","frameRate":30,
      "dimensions":{{"width":1920,"height":1080}},"duration":150,"timeFormat":"frames"}},
      "scenes":[{{"animationModel":{{"roving":false,"logarithmic":{logarithmic},"groupedPosition":true}},
        "duration":150,"attributes":[{{"type":"cameraGroup","attributes":[
        {{"type":"cameraPositionGroup","attributes":[{{"type":"position","attributes":[
          {{"type":"longitude","value":{{"maxValueRange":180,"minValueRange":-180,"relative":0.2}}}},
          {{"type":"latitude","value":{{"maxValueRange":89.9999,"minValueRange":-89.9999,"relative":0.7}}}},
          {{"type":"altitude","value":{{"maxValueRange":65117481,"minValueRange":1,"relative":{s_high}}},
            "keyframes":[{{"time":0,"value":{s_high}}},{{"time":0.8,"value":0.4345}}]}}]}}]}}]}}]}}]}}"#
    )
}

#[test]
fn logarithmic_scene_decodes_altitude_on_the_power_scale() {
    let e = read_esp(logarithmic_project(true).as_bytes()).unwrap();
    assert_eq!(e.model_version, 16);
    let low = e.camera.altitude_m.keyframes[1].value;
    // 1 + 65117480 · 0.4345^15 ≈ 242 m; read linearly the same value is 28,294 km.
    assert!((low - 242.0).abs() < 2.0, "{low}");
    assert!((e.frame(0).position.height_m - 1.0e6).abs() < 1e-3);
    assert!((e.frame(120).position.height_m - low).abs() < 1e-6);
    // Between keyframes the stored value is interpolated: halfway in time is the geometric
    // kind of middle, far below the arithmetic mean of 500 km.
    let mid = e.frame(60).position.height_m;
    let s_mid = (((1.0e6 - 1.0) / 65_117_480.0_f64).powf(1.0 / 15.0) + 0.4345) / 2.0;
    assert!(
        (mid - (1.0 + 65_117_480.0 * s_mid.powi(15))).abs() < 1e-3,
        "{mid}"
    );
    assert!(mid < 50_000.0, "{mid}");
    let linear = read_esp(logarithmic_project(false).as_bytes()).unwrap();
    let wrong = linear.camera.altitude_m.keyframes[1].value;
    assert!((wrong / 1e3 - 28_294.0).abs() < 1.0, "{wrong}");
}

#[test]
fn wide_longitude_ranges_wrap_and_model_versions_16_to_18_read() {
    // A longitude range of 1,080° (−540° to 540°): a keyframe at 179° and one at 181° cross the
    // antimeridian the short way and come out within [−180°, 180°].
    let range = 1080.0;
    let r = |x: f64| (x + 540.0) / range;
    for version in [16, 17, 18] {
        let text = format!(
            r#"{{"modelVersion":{version},"settings":{{"frameRate":30,
          "dimensions":{{"width":1280,"height":720}},"duration":4}},
          "scenes":[{{"duration":4,"attributes":[{{"type":"cameraGroup","attributes":[
            {{"type":"cameraPositionGroup","attributes":[{{"type":"position","attributes":[
              {{"type":"longitude","value":{{"minValueRange":-540,"maxValueRange":540,"relative":{}}},
                "keyframes":[{{"time":0,"value":{}}},{{"time":1,"value":{}}}]}},
              {{"type":"latitude","value":{{"relative":0.4}}}},
              {{"type":"altitude","value":{{"minValueRange":-500,"maxValueRange":65117481,
                 "relative":0.00001}}}}]}}]}}]}}]}}]}}"#,
            r(200.0),
            r(179.0),
            r(181.0)
        );
        let e = read_esp(text.as_bytes()).unwrap();
        assert_eq!(e.model_version, version);
        let lon = |i: usize| e.frame(i).position.longitude_deg;
        assert!((lon(0) - 179.0).abs() < 1e-9, "{}", lon(0));
        assert!((lon(2) - 180.0).abs() < 1e-9, "{}", lon(2));
        assert!((lon(3) + 179.5).abs() < 1e-9, "{}", lon(3));
        assert!((lon(4) + 179.0).abs() < 1e-9, "{}", lon(4));
        assert!((e.camera.longitude_deg.value_at(-1.0) - 179.0).abs() < 1e-9);
    }
}
