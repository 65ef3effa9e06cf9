//! The phases of [`super::measure`], each a named step: the inputs checked and the ENU frame
//! chosen, the alignment (Sim(3), cross-checks, drift, cloud placement), the vote (masks, gates)
//! and the area estimates with their interval.

use super::*;

/// The inputs checked against each other (frame counts, an empty cloud, the field of view, an
/// origin far off) and the ENU frame chosen: its origin and the first frame's field of view.
pub(super) fn checked_frame(
    tracked: &[TrackedCamera],
    poses: &[Pose],
    intrinsics: Option<&[[f64; 4]]>,
    cloud: &PointCloud,
    masks: &dyn MaskSource,
    config: &MeasureConfig,
) -> Result<(Geodetic, LocalFrame, Option<[f64; 2]>), MeasureError> {
    if tracked.len() != poses.len() || tracked.len() != masks.len() {
        return Err(MeasureError::FrameCounts {
            tracked: tracked.len(),
            reconstructed: poses.len(),
            masks: masks.len(),
        });
    }
    if cloud.is_empty() {
        return Err(MeasureError::EmptyCloud);
    }
    if intrinsics.is_none() {
        log::warn!("the reconstruction has no intrinsics: the field of view is not checked");
    }
    let mut fov_vertical_deg = None;
    for (i, (t, k)) in tracked.iter().zip(intrinsics.unwrap_or(&[])).enumerate() {
        let fov = check_fov(i, &t.intrinsics, k, config.consistency.max_fov_mismatch)?;
        fov_vertical_deg.get_or_insert(fov);
    }
    let origin = config.origin.unwrap_or_else(|| mean_origin(tracked));
    let frame = LocalFrame::new(origin);
    if config.origin.is_some() {
        // An origin far from the cameras puts the ENU frame's plane kilometres off the sea.
        let mean = mean_origin(tracked);
        let d = frame.geodetic_to_enu(&mean).xy().norm();
        if d.is_nan() || d > MAX_ORIGIN_DISTANCE_M {
            return Err(MeasureError::OriginFar {
                distance_km: d / 1000.0,
                cameras: [mean.latitude_deg, mean.longitude_deg],
            });
        }
    }

    Ok((origin, frame, fov_vertical_deg))
}

/// What the alignment phase gives: the cameras in ENU, the Sim(3), the aligned poses and cloud
/// (drift taken out), the cross-checks so far and the centres the Sim(3) was fitted on.
pub(super) struct Aligned {
    pub real_cameras: Vec<Camera>,
    pub alignment: Alignment,
    pub aligned_poses: Vec<Pose>,
    pub aligned_cloud: PointCloud,
    pub consistency: Consistency,
    pub drift: DriftReport,
    pub src: Vec<Vector3<f64>>,
    pub dst: Vec<Vector3<f64>>,
    pub align_s: f64,
}

/// Aligns the reconstruction onto the tracked cameras in `frame`, cross-checks it, takes the
/// drift out of the cloud and checks where the cloud lies.
pub(super) fn align_scene(
    tracked: &[TrackedCamera],
    poses: &[Pose],
    cloud: PointCloud,
    frame: &LocalFrame,
    fov_vertical_deg: Option<[f64; 2]>,
    config: &MeasureConfig,
    progress: Progress<'_>,
) -> Result<Aligned, MeasureError> {
    let t0 = Instant::now();
    progress(Stage::Align, 0, 1);
    let real_cameras = enu_cameras(tracked, frame);
    let src: Vec<Vector3<f64>> = poses.iter().map(|p| p.centre).collect();
    let dst: Vec<Vector3<f64>> = real_cameras.iter().map(|c| c.pose.centre).collect();
    let alignment = align(&src, &dst, &config.align)?;
    let sim = &alignment.sim3;
    let aligned_poses: Vec<Pose> = poses.iter().map(|p| sim.apply_pose(p)).collect();
    let tracked_poses: Vec<Pose> = real_cameras.iter().map(|c| c.pose).collect();
    let consistency = Consistency {
        fov_vertical_deg,
        ..cross_check(
            &alignment,
            &aligned_poses,
            &tracked_poses,
            &config.consistency,
        )?
    };
    let mut aligned_cloud = cloud;
    sim.apply_f32_in_place(&mut aligned_cloud.positions);
    let drift = correct_drift(
        &mut aligned_cloud.positions,
        &aligned_poses,
        &real_cameras,
        &config.drift,
    )?;
    let mut consistency = consistency;
    consistency.cloud = cloud_placement(
        &aligned_cloud.positions,
        &real_cameras,
        config.consistency.placement.max_samples,
    );
    if let Some(placement) = &consistency.cloud {
        if let Err(e) = check_placement(placement, &config.consistency.placement) {
            if config.consistency.accept_poor_alignment {
                log::warn!("accepted on request: {e}");
                consistency.accepted_failures.push(e.to_string());
            } else {
                return Err(MeasureError::CloudOffView(e));
            }
        }
    }
    let align_s = t0.elapsed().as_secs_f64();

    Ok(Aligned {
        real_cameras,
        alignment,
        aligned_poses,
        aligned_cloud,
        consistency,
        drift,
        src,
        dst,
        align_s,
    })
}

/// What the vote gives: the counts, the frames' statistics and both rules' island flags.
pub(super) struct Voted {
    pub counts: VoteCounts,
    pub frame_stats: Vec<FrameStats>,
    pub island: Vec<bool>,
    pub island_paper: Vec<bool>,
    pub vote_s: f64,
}

/// Votes every mask onto the aligned cloud and gates the masks (blank, full, inverted, not in
/// view, not agreeing); the agreement is recorded in `a.consistency`.
pub(super) fn vote_scene(
    a: &mut Aligned,
    frames: usize,
    masks: &dyn MaskSource,
    config: &MeasureConfig,
    progress: Progress<'_>,
) -> Result<Voted, MeasureError> {
    let Aligned {
        real_cameras,
        aligned_poses,
        aligned_cloud,
        consistency,
        ..
    } = a;
    let t1 = Instant::now();
    let mut configs = vec![config.vote];
    if config.paper_pass {
        configs.push(config.paper_vote());
    }
    let total = frames as u64;
    progress(Stage::Vote, 0, total);
    // Frames whose mask marks some island pixel, and frames whose mask marks every pixel.
    let frames_with_island = AtomicUsize::new(0);
    let frames_all_island = AtomicUsize::new(0);
    // What each mask shows along its border and where the orbit looks (the polarity gate).
    let poi = crate::method::camera::orbit_centre(real_cameras, 0.0)
        .map(|[x, y]| Vector3::new(x, y, 0.0));
    let shapes = std::sync::Mutex::new(vec![None; frames]);
    let load = |i: usize| -> Result<(Camera, Mask), MaskLoadError> {
        let camera = &real_cameras[i];
        let prompt = poi.and_then(|p| camera.project(&p, 0.0)).map(|(u, v, _)| {
            [
                (f64::from(u) + 0.5) / f64::from(camera.intrinsics.width.max(1)),
                (f64::from(v) + 0.5) / f64::from(camera.intrinsics.height.max(1)),
            ]
        });
        let mask = masks.mask_at(i, prompt).map_err(MaskLoadError)?;
        let (any, all) = island_extent(mask.bits());
        if any {
            frames_with_island.fetch_add(1, Ordering::Relaxed);
        }
        if all {
            frames_all_island.fetch_add(1, Ordering::Relaxed);
        }
        let shape = mask_shape(&mask, Some(&real_cameras[i]), poi);
        if let Some(s) = shapes.lock().ok().as_mut().and_then(|v| v.get_mut(i)) {
            *s = Some(shape);
        }
        let pose = match config.project_with {
            ProjectWith::Reconstruction => aligned_poses[i],
            ProjectWith::Tracking => real_cameras[i].pose,
        };
        let camera = Camera {
            intrinsics: real_cameras[i]
                .intrinsics
                .scaled_to(mask.width(), mask.height()),
            pose,
        };
        Ok((camera, mask))
    };
    let voted = vote_frames_in_place(
        &mut aligned_cloud.positions,
        frames,
        &configs,
        &config.frames,
        load,
        &|done| progress(Stage::Vote, done as u64, total),
    )
    .map_err(|e| match e {
        FramesError::Load { frame, source } => MeasureError::Mask {
            frame,
            source: source.0,
        },
        FramesError::Vote { frame, source } => MeasureError::Vote { frame, source },
    })?;
    // Every frame was loaded once; masks that mark nothing, or everything, say nothing about
    // the island and would only fail later as a generic area error.
    if frames_with_island.load(Ordering::Relaxed) == 0 {
        return Err(MeasureError::NoIslandInMasks);
    }
    if frames_all_island.load(Ordering::Relaxed) == frames {
        return Err(MeasureError::AllMasksFull);
    }
    let shapes = shapes.into_inner().unwrap_or_default();
    check_polarity(&shapes, &config.consistency.polarity)?;
    if voted[0].frame_stats.iter().all(|s| s.points_in_frame == 0) {
        return Err(MeasureError::NotInView {
            points: aligned_cloud.len(),
            frames,
        });
    }
    let mut voted = voted.into_iter();
    let (Some(main), paper_voted) = (voted.next(), voted.next()) else {
        unreachable!("vote_frames returns one result per configuration")
    };
    let FramesVote {
        counts,
        frame_stats,
    } = main;
    let paper_counts = paper_voted.map(|p| p.counts);
    let agreement = mask_agreement(&counts, &config.consistency.agreement);
    consistency.masks = Some(agreement);
    if let Err(e) = check_agreement(&agreement, &config.consistency.agreement) {
        // With a poor alignment accepted the cloud is off, and the masks cannot agree through
        // it: that failure is the alignment's, recorded, not the masks'.
        let alignment_accepted = !consistency.accepted_failures.is_empty();
        if config.consistency.agreement.accept_poor_masks || alignment_accepted {
            log::warn!("accepted on request: {e}");
            consistency.accepted_failures.push(e.to_string());
        } else {
            return Err(MeasureError::PoorMasks(e));
        }
    } else if agreement.ambiguous_share > config.consistency.agreement.warn_ambiguous_share {
        log::warn!(
            "the masks agree less than usual through the cloud: {:.0} % of the points some mask \
             calls island get split votes (0-20 % on well-matched masks)",
            100.0 * agreement.ambiguous_share
        );
    }
    let island = counts.classify(&config.vote.rule);
    let island_paper = paper_counts
        .as_ref()
        .unwrap_or(&counts)
        .classify(&VoteRule::paper());
    let vote_s = t1.elapsed().as_secs_f64();

    Ok(Voted {
        counts,
        frame_stats,
        island,
        island_paper,
        vote_s,
    })
}

/// The area estimates: the paper's, atoll's robust one, the paper's grid on atoll's points and
/// the headline's interval.
pub(super) struct Areas {
    pub paper: PaperArea,
    pub robust: RobustArea,
    pub paper_grid_on_robust_votes: Option<PaperArea>,
    pub interval: AreaInterval,
    pub area_s: f64,
}

/// Estimates the areas of the voted island points and the headline's interval.
pub(super) fn estimate_areas(
    a: &Aligned,
    v: &Voted,
    config: &MeasureConfig,
    progress: Progress<'_>,
) -> Result<Areas, MeasureError> {
    let (aligned_cloud, src, dst) = (&a.aligned_cloud, &a.src, &a.dst);
    let (island, island_paper, counts) = (&v.island, &v.island_paper, &v.counts);
    let t2 = Instant::now();
    progress(Stage::Grid, 0, 1);
    let xy = |flags: &[bool]| -> Vec<[f64; 2]> {
        aligned_cloud
            .positions
            .iter()
            .zip(flags)
            .filter(|(_, f)| **f)
            .map(|(p, _)| [f64::from(p[0]), f64::from(p[1])])
            .collect()
    };
    // Two estimates at a time, side by side (their serial steps overlap): at most two islands'
    // coordinates (16 bytes an island point each) and their neighbour searches alive.
    let (paper, robust) = rayon::join(
        || paper_area(&xy(island_paper), &config.paper_area),
        || -> Result<_, AreaError> {
            let island_xy = xy(island);
            let robust = robust_area(&island_xy, &config.area)?;
            let paper_grid = paper_area_with_spacing(
                &island_xy,
                Some(robust.mean_spacing_m),
                &config.paper_area,
            )
            .ok();
            Ok((robust, paper_grid))
        },
    );
    let (paper, (robust, paper_grid_on_robust_votes)) = (paper?, robust?);
    let [looser, stricter] = rule_bounds(&config.vote.rule, config.interval.rule_margin);
    let rule_area_m2 = |rule: &VoteRule| {
        let quick = AreaConfig {
            bootstrap_replicates: 0,
            ..config.area
        };
        // An empty or degenerate set under the stricter rule has no area: count it as none.
        robust_area(&xy(&counts.classify(rule)), &quick).map_or(0.0, |a| a.area_m2)
    };
    let rule_areas_m2: [f64; 2] = {
        let (a, b) = rayon::join(|| rule_area_m2(&looser), || rule_area_m2(&stricter));
        [a, b]
    };
    let scale_rel_sd = scale_jackknife(src, dst, config.interval.scale_blocks, &config.align)?;
    let interval = combine(
        &IntervalParts {
            area_m2: robust.area_m2,
            sampling_interval_m2: robust.interval_m2,
            sampling_confidence: robust.confidence,
            scale_rel_sd,
            rule_areas_m2,
        },
        &config.interval,
    );
    let area_s = t2.elapsed().as_secs_f64();
    Ok(Areas {
        paper,
        robust,
        paper_grid_on_robust_votes,
        interval,
        area_s,
    })
}
