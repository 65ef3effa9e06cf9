//! `atoll plan (NAME | --lat LAT --lon LON) --out FILE.esp`: a Google Earth Studio orbit round an
//! island, and its camera path as GeoJSON.

use super::ui::Ui;
use super::UsageError;
use anyhow::Context;
use atoll::gazetteer::coast::CoastConfig;
use atoll::gazetteer::describe::hit_text;
use atoll::gazetteer::Gazetteer;
use atoll::io::esp::{write_esp, EspProject};
use atoll::io::output::write_file_atomic;
use atoll::method::plan::site::{site_at_point, PointSite, DEFAULT_EXTENT_M};
use atoll::method::plan::{plan_orbit, preview::path_geojson, PlanConfig, Site};
use std::path::{Path, PathBuf};

/// Arguments of `atoll plan`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// Island name, looked up in the embedded gazetteer (see `atoll locate`).
    #[arg(conflicts_with_all = ["lat", "lon"])]
    pub name: Option<String>,
    /// Island centre latitude, degrees north (WGS 84), instead of a name.
    #[arg(long, allow_hyphen_values = true)]
    pub lat: Option<f64>,
    /// Island centre longitude, degrees east (WGS 84), instead of a name.
    #[arg(long, allow_hyphen_values = true)]
    pub lon: Option<f64>,
    /// Project file to write (.esp); the camera path goes to FILE.path.geojson beside it.
    #[arg(long, short)]
    pub out: PathBuf,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
    /// Orbit radius, metres from the island centre (default: frame the island).
    #[arg(long)]
    pub radius: Option<f64>,
    /// Camera altitude above sea level, metres (default: frame the island).
    #[arg(long)]
    pub altitude: Option<f64>,
    /// Number of rendered frames, evenly round one orbit.
    #[arg(long, default_value_t = PlanConfig::default().frames)]
    pub frames: usize,
    /// Vertical field of view, degrees.
    #[arg(long, default_value_t = PlanConfig::default().fov_deg)]
    pub fov: f64,
    /// View angle to the island centre off nadir, degrees (unless radius and altitude are both given).
    #[arg(long, default_value_t = PlanConfig::default().tilt_deg)]
    pub tilt: f64,
    /// Render size, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "1920x1080", value_parser = super::parse_size)]
    pub size: (u32, u32),
    /// Frames per second.
    #[arg(long, default_value_t = PlanConfig::default().frame_rate)]
    pub fps: f64,
    /// Island size, metres (with --lat/--lon: the point is the centre and this the size; without
    /// it the GSHHG island polygon holding the point, or with the nearest coast, gives both; with
    /// a name: overrides
    /// the gazetteer's).
    #[arg(long)]
    pub extent: Option<f64>,
    /// Extra gazetteer file (CSV with name,lat,lon columns, GeoJSON, or a GeoNames dump such as
    /// allCountries.txt, streamed), searched with the embedded one.
    #[arg(long)]
    pub gazetteer: Option<PathBuf>,
}

/// The camera path file beside `esp`: `NAME.esp` → `NAME.path.geojson`.
pub fn path_file(esp: &Path) -> PathBuf {
    esp.with_extension("path.geojson")
}

fn site(args: &PlanArgs, ui: &Ui) -> anyhow::Result<Site> {
    match (&args.name, args.lat, args.lon) {
        (Some(name), _, _) => {
            let g = match &args.gazetteer {
                Some(path) => Gazetteer::with_user_file(path)
                    .with_context(|| format!("loading --gazetteer {}", path.display()))?,
                None => Gazetteer::embedded(),
            };
            let place = g.locate(name)?;
            let (latitude_deg, longitude_deg) = place.centre_deg();
            let extent_m = match args.extent {
                Some(e) => e,
                None if place.extent_m() > 0.0 => place.extent_m(),
                // A point (a GeoNames island): the GSHHG island polygon holding it, when it
                // is one small enough to orbit; else the default size, with a warning.
                None => match site_at_point(
                    &g,
                    place.latitude_deg,
                    place.longitude_deg,
                    &CoastConfig::default(),
                ) {
                    Ok(PointSite::Island { site, hit, .. }) if hit.distance_m == 0.0 => {
                        ui.say(&format!(
                            "{}: size from the coastline outline ({})",
                            place.name,
                            hit_text(&hit, None)
                        ));
                        site.extent_m
                    }
                    _ => {
                        ui.say(&format!(
                        "warning: the gazetteer has no size for {}; assuming {DEFAULT_EXTENT_M} m (give --extent)",
                        place.name
                    ));
                        DEFAULT_EXTENT_M
                    }
                },
            };
            ui.say(&format!("island: {}", place.describe()));
            Ok(Site {
                name: place.name.clone(),
                latitude_deg,
                longitude_deg,
                extent_m,
            })
        }
        (None, Some(lat), Some(lon)) => point_site(args, ui, lat, lon),
        (None, None, None) => Err(UsageError(
            "give an island NAME, or its centre with --lat LAT --lon LON".into(),
        )
        .into()),
        (None, _, _) => Err(UsageError("give both --lat and --lon".into()).into()),
    }
}

/// The site for `--lat/--lon`: with `--extent`, the point itself; otherwise the GSHHG land
/// polygon holding the point, or with the nearest coast, gives the orbit's centre and the
/// island's size (a point on
/// a landmass too large to orbit keeps the point and the default size, with a warning).
fn point_site(args: &PlanArgs, ui: &Ui, lat: f64, lon: f64) -> anyhow::Result<Site> {
    let valid = (-90.0..=90.0).contains(&lat) && (-180.0..=180.0).contains(&lon);
    if let Some(extent_m) = args.extent {
        return Ok(Site::at_point(lat, lon, extent_m));
    }
    if !valid {
        // plan_orbit says what is wrong with the coordinates.
        return Ok(Site::at_point(lat, lon, DEFAULT_EXTENT_M));
    }
    let g = match &args.gazetteer {
        Some(path) => Gazetteer::with_user_file(path)
            .with_context(|| format!("loading --gazetteer {}", path.display()))?,
        None => Gazetteer::embedded(),
    };
    match site_at_point(&g, lat, lon, &CoastConfig::default()) {
        Ok(PointSite::Island { site, hit, named }) => {
            ui.say(&format!("island: {}", hit_text(&hit, named.as_ref())));
            Ok(site)
        }
        Ok(PointSite::TooLarge {
            site,
            hit,
            extent_m,
        }) => {
            eprintln!(
                "warning: the point lies on GSHHG polygon {} ({:.0} km², {:.0} km across), too \
                 large to orbit; orbiting the point with {DEFAULT_EXTENT_M} m (give --extent)",
                hit.polygon.id,
                hit.polygon.area_m2 / 1e6,
                extent_m / 1e3
            );
            Ok(site)
        }
        Err(e) => {
            let e = super::locate::with_flags(e);
            eprintln!(
                "warning: {e:#}; orbiting the point with {DEFAULT_EXTENT_M} m (give --extent)"
            );
            Ok(Site::at_point(lat, lon, DEFAULT_EXTENT_M))
        }
    }
}

/// Runs `atoll plan`.
pub fn run(args: PlanArgs, ui: &Ui) -> anyhow::Result<()> {
    if args.out.extension().and_then(|e| e.to_str()) != Some("esp") {
        return Err(UsageError(format!(
            "--out {} must end in .esp (Google Earth Studio opens projects by that name)",
            args.out.display()
        ))
        .into());
    }
    let geojson_path = path_file(&args.out);
    for p in [&args.out, &geojson_path] {
        if p.exists() && !args.force {
            return Err(UsageError(format!(
                "{} exists; use --force to overwrite it",
                p.display()
            ))
            .into());
        }
    }
    let site = site(&args, ui)?;
    let cfg = PlanConfig {
        radius_m: args.radius,
        altitude_m: args.altitude,
        frames: args.frames,
        fov_deg: args.fov,
        width: args.size.0,
        height: args.size.1,
        frame_rate: args.fps,
        tilt_deg: args.tilt,
        ..PlanConfig::default()
    };
    let plan = plan_orbit(&site, &cfg).map_err(|e| {
        UsageError(format!(
            "{e} (the orbit is set by --radius, --altitude, --tilt, --fov, --frames, --size, \
             --fps and --extent)"
        ))
    })?;
    let mut esp = EspProject::from_plan(&plan);
    // Rendered frames are named after the project: use the file's stem, not a free-form name.
    if let Some(stem) = args.out.file_stem().and_then(|s| s.to_str()) {
        esp.name = stem.to_string();
    }
    // Each file is written beside itself and renamed into place: a failed write leaves the
    // previous file (or none) and no partial one.
    let mut esp_bytes = Vec::new();
    write_esp(&mut esp_bytes, &esp)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    write_file_atomic(&args.out, |w| w.write_all(&esp_bytes))?;
    let text = serde_json::to_string_pretty(&path_geojson(&plan))? + "\n";
    write_file_atomic(&geojson_path, |w| w.write_all(text.as_bytes()))?;
    for line in plan.summary() {
        ui.say(&line);
    }
    for w in &plan.warnings {
        eprintln!("warning: {w}");
    }
    if !plan.warnings.is_empty() {
        eprintln!("(the orbit is set by --radius, --altitude, --tilt and --fov)");
    }
    ui.say(&format!(
        "wrote {} and {}",
        args.out.display(),
        geojson_path.display()
    ));
    Ok(())
}
