//! The site to orbit round a point (WGS 84 degrees): the GSHHG land polygon holding it, or the
//! one with the nearest coast, gives the orbit's centre and the island's size.

use super::Site;
use crate::gazetteer::coast::{CoastConfig, CoastError, CoastHit};
use crate::gazetteer::describe::point_place;
use crate::gazetteer::{Gazetteer, Place};

/// Island size assumed when nothing tells it, metres.
pub const DEFAULT_EXTENT_M: f64 = 500.0;
/// Largest island framed from its land polygon (the orbit planner's limit), metres.
pub const MAX_ORBIT_EXTENT_M: f64 = 1e6;

impl Site {
    /// The point itself as the centre of an island `extent_m` metres across, named after its
    /// coordinates.
    ///
    /// ```
    /// use atoll::method::plan::Site;
    /// let site = Site::at_point(40.68993, -74.04536, 500.0);
    /// assert_eq!(site.name, "40.68993, -74.04536");
    /// ```
    pub fn at_point(latitude_deg: f64, longitude_deg: f64, extent_m: f64) -> Site {
        Site {
            name: format!("{latitude_deg:.5}, {longitude_deg:.5}"),
            latitude_deg,
            longitude_deg,
            extent_m,
        }
    }
}

/// What the land at a point gives to orbit.
#[derive(Debug, Clone)]
pub enum PointSite {
    /// The land polygon frames the orbit: its box's centre, its size, and the gazetteer's name
    /// when a place matches (else the point's coordinates).
    Island {
        /// The site.
        site: Site,
        /// The polygon found.
        hit: CoastHit,
        /// The gazetteer place it is, if any.
        named: Option<Place>,
    },
    /// The point lies on land too large to orbit ([`MAX_ORBIT_EXTENT_M`]): the site is the
    /// point with [`DEFAULT_EXTENT_M`].
    TooLarge {
        /// The site.
        site: Site,
        /// The polygon found.
        hit: CoastHit,
        /// That land's size, metres.
        extent_m: f64,
    },
}

/// The site round the point `latitude_deg`, `longitude_deg`, from the land polygon there.
///
/// ```
/// use atoll::gazetteer::{coast::CoastConfig, Gazetteer};
/// use atoll::method::plan::site::{site_at_point, PointSite};
/// let found = site_at_point(&Gazetteer::embedded(), 40.6990, -74.0400, &CoastConfig::default());
/// let PointSite::Island { site, .. } = found.unwrap() else { panic!("an island") };
/// assert_eq!(site.name, "Ellis Island");
/// ```
pub fn site_at_point(
    gazetteer: &Gazetteer,
    latitude_deg: f64,
    longitude_deg: f64,
    config: &CoastConfig,
) -> Result<PointSite, CoastError> {
    let (place, hit, named) = point_place(gazetteer, latitude_deg, longitude_deg, config)?;
    let extent_m = place.extent_m();
    if extent_m >= MAX_ORBIT_EXTENT_M {
        return Ok(PointSite::TooLarge {
            site: Site::at_point(latitude_deg, longitude_deg, DEFAULT_EXTENT_M),
            hit,
            extent_m,
        });
    }
    let (lat, lon) = place.centre_deg();
    let name = named.as_ref().map_or_else(
        || Site::at_point(latitude_deg, longitude_deg, 0.0).name,
        |n| n.name.clone(),
    );
    Ok(PointSite::Island {
        site: Site {
            name,
            latitude_deg: lat,
            longitude_deg: lon,
            extent_m,
        },
        hit,
        named,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_islands_frame_the_orbit_and_continents_do_not() {
        let g = Gazetteer::embedded();
        let c = CoastConfig::default();
        match site_at_point(&g, 40.6990, -74.0400, &c).unwrap() {
            PointSite::Island { site, named, .. } => {
                assert!(named.is_some());
                assert!(site.extent_m > 100.0 && site.extent_m < MAX_ORBIT_EXTENT_M);
            }
            other => panic!("{other:?}"),
        }
        // Kansas: on the North American landmass.
        match site_at_point(&g, 38.5, -98.0, &c).unwrap() {
            PointSite::TooLarge { site, extent_m, .. } => {
                assert!(extent_m >= MAX_ORBIT_EXTENT_M);
                assert_eq!(site.extent_m, DEFAULT_EXTENT_M);
                assert_eq!((site.latitude_deg, site.longitude_deg), (38.5, -98.0));
            }
            other => panic!("{other:?}"),
        }
    }
}
