//! Why the markers gave no camera pose.

use thiserror::Error;

/// Errors of [`super::find_markers`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MarkerError {
    /// The image and its segmentation (or the camera model) disagree on the frame size: they
    /// are not of the same frame, or not of this camera.
    #[error(
        "markers: image {image:?}, segmentation {segmentation:?} and camera {camera:?} \
         (width, height) differ"
    )]
    SizeMismatch {
        image: (u32, u32),
        segmentation: (u32, u32),
        camera: (u32, u32),
    },
    /// No round dark blob of a marker's size near where the nominal mount puts these
    /// markers (indices as in the cell file): covered by a part or merged with one,
    /// outside the image, or the camera is far off its mount. `near_px[k]` is the nominal
    /// projection of `markers[k]` (`None` behind the camera or not finite).
    #[error("{}", missing_message(markers, near_px))]
    Missing {
        markers: Vec<usize>,
        near_px: Vec<Option<[f64; 2]>>,
    },
    /// Two markers took the same blob, or the centres admit no unique homography or pose
    /// (three nearly collinear, the plane seen edge-on or behind the camera).
    #[error("markers: degenerate geometry: {reason}")]
    Degenerate { reason: String },
    /// The refined pose does not reproject the marker centres: a wrong blob was taken for
    /// a marker, or the intrinsics do not fit this camera.
    #[error(
        "markers: the camera pose reprojects the markers with rms {rms_px:.3} px (bound {bound_px} px)"
    )]
    PoorFit { rms_px: f64, bound_px: f64 },
}

/// "no markers on image" when all four are missing, else which ones and where they were
/// looked for.
fn missing_message(markers: &[usize], near_px: &[Option<[f64; 2]>]) -> String {
    if markers.len() >= 4 {
        return "markers: no markers on image".into();
    }
    let at = |k: usize| match near_px.get(k).copied().flatten() {
        Some([u, v]) => format!(
            "marker {} not found near pixel ({u:.1}, {v:.1})",
            markers[k]
        ),
        None => format!("marker {} not found (behind the camera)", markers[k]),
    };
    let parts: Vec<String> = (0..markers.len()).map(at).collect();
    format!("markers: {}", parts.join("; "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_missing_markers() {
        let e = MarkerError::Missing {
            markers: vec![2],
            near_px: vec![Some([301.3, 1800.0])],
        };
        assert_eq!(
            e.to_string(),
            "markers: marker 2 not found near pixel (301.3, 1800.0)"
        );
        let all = MarkerError::Missing {
            markers: vec![0, 1, 2, 3],
            near_px: vec![None; 4],
        };
        assert_eq!(all.to_string(), "markers: no markers on image");
    }
}
