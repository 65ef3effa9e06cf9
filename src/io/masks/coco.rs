//! COCO run-length masks, as SAM's and SAM 2's automatic mask generators write them
//! (`output_mode="coco_rle"`, pycocotools' `mask.encode`): `{"size": [h, w], "counts": "..."}`,
//! the counts either pycocotools' compressed string or a list of run lengths, runs down the
//! columns (Fortran order), starting with background.
//!
//! A JSON file holds one frame (a list of annotations, `{"annotations": [...]}`, or one RLE) or
//! every frame (COCO results with `image_id`, a COCO dataset with `images` and `annotations`, or
//! an object keyed by frame name); [`read_coco_frames`] returns the instances of each frame.

use crate::method::mask::Mask;
use serde_json::Value;

/// Why a COCO mask file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CocoError {
    /// Not JSON.
    #[error("not valid JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// JSON, but not a shape of COCO masks atoll knows.
    #[error(
        "{0}; expected COCO run-length masks ({{\"size\": [h, w], \"counts\": ...}}) in a list of \
         annotations, a COCO result list with image_id, or a COCO dataset"
    )]
    Shape(String),
    /// An RLE whose runs do not add up to its size.
    #[error("annotation {index}: its runs cover {covered} pixels of a {height}×{width} mask")]
    Runs {
        /// The annotation's index in its frame.
        index: usize,
        /// Pixels the runs cover.
        covered: u64,
        /// Rows.
        height: u32,
        /// Columns.
        width: u32,
    },
    /// A mask too large to be a frame's.
    #[error(
        "mask size {width}×{height} exceeds the {}-pixel limit for masks",
        super::MAX_MASK_PIXELS
    )]
    TooLarge {
        /// Width, pixels.
        width: u32,
        /// Height, pixels.
        height: u32,
    },
}

/// Decodes pycocotools' compressed counts string (`rleFrString` of its `maskApi.c`).
///
/// ```
/// use atoll::io::masks::coco::decode_counts;
/// // pycocotools.mask.encode of a 4 × 5 mask with two 2 × 2 blocks of ones.
/// assert_eq!(decode_counts("92203"), vec![9, 2, 2, 2, 5]);
/// ```
pub fn decode_counts(s: &str) -> Vec<u64> {
    let bytes = s.as_bytes();
    let mut counts: Vec<i64> = Vec::new();
    let mut p = 0;
    while p < bytes.len() {
        let (mut x, mut k, mut more) = (0i64, 0u32, true);
        while more && p < bytes.len() {
            let c = i64::from(bytes[p]) - 48;
            x |= (c & 0x1f) << (5 * k);
            more = c & 0x20 != 0;
            p += 1;
            k += 1;
            if !more && (c & 0x10) != 0 && 5 * k < 64 {
                x |= -1i64 << (5 * k);
            }
        }
        if counts.len() > 2 {
            x += counts[counts.len() - 2];
        }
        counts.push(x);
    }
    counts.into_iter().map(|c| c.max(0) as u64).collect()
}

/// The mask of one RLE object (`index`: its place in the frame, for errors).
pub fn rle_mask(rle: &Value, index: usize) -> Result<Mask, CocoError> {
    let shape = |what: &str| CocoError::Shape(format!("annotation {index}: {what}"));
    let size = rle
        .get("size")
        .and_then(Value::as_array)
        .filter(|s| s.len() == 2)
        .ok_or_else(|| shape("no size [height, width]"))?;
    let dim = |v: &Value| v.as_u64().and_then(|x| u32::try_from(x).ok());
    let (height, width) = match (dim(&size[0]), dim(&size[1])) {
        (Some(h), Some(w)) => (h, w),
        _ => return Err(shape("size is not two whole numbers")),
    };
    if u64::from(width) * u64::from(height) > super::MAX_MASK_PIXELS {
        return Err(CocoError::TooLarge { width, height });
    }
    let counts = match rle.get("counts") {
        Some(Value::String(s)) => decode_counts(s),
        Some(Value::Array(a)) => a
            .iter()
            .map(|c| {
                c.as_u64()
                    .ok_or_else(|| shape("a run length is not a whole number"))
            })
            .collect::<Result<_, _>>()?,
        _ => return Err(shape("no counts")),
    };
    let total = u64::from(width) * u64::from(height);
    let covered: u64 = counts.iter().sum();
    if covered != total {
        return Err(CocoError::Runs {
            index,
            covered,
            height,
            width,
        });
    }
    let (w, h) = (width as usize, height as usize);
    let mut bits = vec![false; w * h];
    let mut at = 0usize;
    for (k, &run) in counts.iter().enumerate() {
        let run = run as usize;
        if k % 2 == 1 {
            // Column-major index i is row i % h of column i / h.
            for i in at..at + run {
                bits[(i % h) * w + i / h] = true;
            }
        }
        at += run;
    }
    Mask::new(width, height, bits).ok_or_else(|| shape("size and runs disagree"))
}

/// The RLE of an annotation: its `segmentation`, or the object itself when it is one.
fn rle_of(annotation: &Value) -> &Value {
    annotation.get("segmentation").unwrap_or(annotation)
}

/// The RLE objects of one frame: a list of annotations, `{"annotations": [...]}`, or one RLE.
fn frame_rles(v: &Value) -> Result<Vec<Value>, CocoError> {
    let list: Vec<&Value> = match v {
        Value::Array(a) => a.iter().collect(),
        Value::Object(o) if o.contains_key("annotations") => o["annotations"]
            .as_array()
            .ok_or_else(|| CocoError::Shape("annotations is not a list".into()))?
            .iter()
            .collect(),
        Value::Object(o) if o.contains_key("counts") || o.contains_key("segmentation") => vec![v],
        _ => return Err(CocoError::Shape("no annotations".into())),
    };
    Ok(list.into_iter().map(|a| rle_of(a).clone()).collect())
}

/// Decodes the RLE objects of one frame into its instance masks.
pub fn decode_frame(rles: &[Value]) -> Result<Vec<Mask>, CocoError> {
    rles.iter()
        .enumerate()
        .map(|(i, r)| rle_mask(r, i))
        .collect()
}

/// Whether a JSON value holds every frame (COCO results, a COCO dataset, or frames by name)
/// rather than one.
fn holds_frames(v: &Value) -> bool {
    match v {
        Value::Array(a) => a.first().is_some_and(|x| x.get("image_id").is_some()),
        Value::Object(o) => {
            o.contains_key("images")
                || (!o.contains_key("annotations")
                    && !o.contains_key("counts")
                    && !o.contains_key("segmentation")
                    && o.values().all(|x| x.is_array() || x.is_object()))
        }
        _ => false,
    }
}

/// The RLE objects of each frame in one file's JSON (decode them with [`decode_frame`]):
/// `Some(frames)` when the file holds every frame (in image-id order, file-name order for a
/// dataset, natural key order for frames by name), `None` when it holds one frame (read it with
/// [`read_coco_frame`]).
///
/// ```
/// use atoll::io::masks::coco::{decode_frame, read_coco_frames};
/// let json = r#"[{"image_id": 2, "segmentation": {"size": [2, 2], "counts": [0, 4]}},
///               {"image_id": 1, "segmentation": {"size": [2, 2], "counts": [3, 1]}}]"#;
/// let frames = read_coco_frames(json.as_bytes()).unwrap().unwrap();
/// assert_eq!(frames.len(), 2);
/// let first = decode_frame(&frames[0]).unwrap(); // image 1 first
/// assert_eq!(first[0].bits(), [false, false, false, true]); // pixels, row-major
/// ```
pub fn read_coco_frames<R: std::io::Read>(r: R) -> Result<Option<Vec<Vec<Value>>>, CocoError> {
    let v: Value = serde_json::from_reader(r)?;
    if !holds_frames(&v) {
        return Ok(None);
    }
    let id_key = |x: &Value| -> String {
        match x {
            Value::Number(n) => format!("{:020}", n.as_u64().unwrap_or(0)),
            Value::String(s) => s.clone(),
            _ => String::new(),
        }
    };
    let add = |keyed: &mut Vec<(String, Vec<Value>)>, key: String, ann: &Value| match keyed
        .iter_mut()
        .find(|(k, _)| *k == key)
    {
        Some((_, list)) => list.push(rle_of(ann).clone()),
        None => keyed.push((key, vec![rle_of(ann).clone()])),
    };
    let mut keyed: Vec<(String, Vec<Value>)> = Vec::new();
    match &v {
        Value::Array(a) => {
            for ann in a {
                add(
                    &mut keyed,
                    id_key(ann.get("image_id").unwrap_or(&Value::Null)),
                    ann,
                );
            }
            keyed.sort_by(|a, b| natord(&a.0, &b.0));
        }
        Value::Object(o) if o.contains_key("images") => {
            let images = o["images"]
                .as_array()
                .ok_or_else(|| CocoError::Shape("images is not a list".into()))?;
            // Every image is a frame, also one with no annotation (a blank frame).
            let mut by_name: Vec<(String, String)> = images
                .iter()
                .map(|im| {
                    let name = im.get("file_name").and_then(Value::as_str).unwrap_or("");
                    (
                        id_key(im.get("id").unwrap_or(&Value::Null)),
                        name.to_string(),
                    )
                })
                .collect();
            by_name.sort_by(|a, b| natord(&a.1, &b.1).then(a.0.cmp(&b.0)));
            keyed = by_name
                .into_iter()
                .map(|(id, _)| (id, Vec::new()))
                .collect();
            for ann in o
                .get("annotations")
                .and_then(Value::as_array)
                .into_iter()
                .flatten()
            {
                let key = id_key(ann.get("image_id").unwrap_or(&Value::Null));
                if let Some((_, list)) = keyed.iter_mut().find(|(k, _)| *k == key) {
                    list.push(rle_of(ann).clone());
                }
            }
        }
        Value::Object(o) => {
            let mut names: Vec<&String> = o.keys().collect();
            names.sort_by(|a, b| natord(a, b));
            for n in names {
                keyed.push((n.clone(), frame_rles(&o[n.as_str()])?));
            }
        }
        _ => {}
    }
    Ok(Some(keyed.into_iter().map(|(_, m)| m).collect()))
}

/// The instances of a file holding one frame.
pub fn read_coco_frame<R: std::io::Read>(r: R) -> Result<Vec<Mask>, CocoError> {
    let v: Value = serde_json::from_reader(r)?;
    decode_frame(&frame_rles(&v)?)
}

/// Natural order of names (digit runs compared as numbers), as the mask folder's listing.
fn natord(a: &str, b: &str) -> std::cmp::Ordering {
    super::natural_cmp(a, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_go_down_the_columns_and_bad_runs_are_refused() {
        let rle = serde_json::json!({"size": [4, 5], "counts": "92203"});
        let m = rle_mask(&rle, 0).unwrap();
        let set: Vec<(u32, u32)> = (0..4)
            .flat_map(|v| (0..5).map(move |u| (u, v)))
            .filter(|&(u, v)| m.get(u, v))
            .collect();
        assert_eq!(set, [(2, 1), (3, 1), (2, 2), (3, 2)]);
        let bad = serde_json::json!({"size": [4, 5], "counts": [3, 2]});
        assert!(matches!(
            rle_mask(&bad, 3),
            Err(CocoError::Runs {
                index: 3,
                covered: 5,
                ..
            })
        ));
    }

    #[test]
    fn one_frame_files_are_not_taken_for_all_frames() {
        let sam = r#"[{"segmentation": {"size": [1, 2], "counts": [1, 1]}, "predicted_iou": 0.9}]"#;
        assert!(read_coco_frames(sam.as_bytes()).unwrap().is_none());
        assert_eq!(read_coco_frame(sam.as_bytes()).unwrap().len(), 1);
        let named = r#"{"f10.png": [], "f2.png": [{"size": [1, 1], "counts": [0, 1]}]}"#;
        let frames = read_coco_frames(named.as_bytes()).unwrap().unwrap();
        assert_eq!(frames.iter().map(Vec::len).collect::<Vec<_>>(), [1, 0]);
    }
}
