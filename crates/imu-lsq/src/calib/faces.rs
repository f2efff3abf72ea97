//! Matching poses to the six faces of table 2.

use imu_model::{SpsFace, StaticPose};
use nalgebra::Vector3;

use super::Warning;
use crate::LsqError;

/// The outcome of matching poses to the table-2 faces.
#[derive(Clone, Debug, PartialEq)]
pub struct FaceMatch {
    /// For each face in table-2 order, the index of the first pose that matched it.
    pub pose_of_face: [usize; 6],
    /// Further poses of a face already matched (a face recorded twice): `(face, pose)`.
    /// They are observations of that face too.
    pub again: Vec<(SpsFace, usize)>,
    /// Poses left out and duplicate faces.
    pub warnings: Vec<Warning>,
}

/// Matches each pose to the table-2 face its label names ([`SpsFace::from_label`]: user-given
/// poses such as `x_p`), or else to the face whose direction is within `tolerance_deg` of the
/// pose's mean (after removing the offset of raw-count data).
///
/// The offset: when the pose means are about `r` long (SI data with small biases), the
/// directions are taken as they are; otherwise (raw counts around a large offset) relative
/// to the per-axis mid-range of the means, which is the bias when both faces of each axis
/// are present. Poses matching no face (edges, corners) are left out with a warning; a face
/// matched by several poses keeps them all (named in a warning); a face with no pose is an
/// error.
///
/// ```
/// use imu_lsq::match_faces;
/// use imu_model::{SpsFace, StaticPose};
/// use nalgebra::Vector3;
/// let g = 9.8;
/// let mut poses: Vec<StaticPose> = SpsFace::ALL.iter().rev()
///     .map(|f| StaticPose::new(f.to_string(), vec![f.reference(g)])).collect();
/// poses.push(StaticPose::new("corner", vec![Vector3::new(1.0, 1.0, 1.0).normalize() * g]));
/// let m = match_faces(&poses, g, 15.0).unwrap();
/// assert_eq!(m.pose_of_face[0], 5); // X up was given last of the six
/// assert_eq!(m.warnings.len(), 1);  // the corner is left out
/// ```
pub fn match_faces(
    poses: &[StaticPose],
    reference_magnitude: f64,
    tolerance_deg: f64,
) -> Result<FaceMatch, LsqError> {
    let means: Vec<(Vector3<f64>, usize)> = poses
        .iter()
        .map(|p| Ok((p.statistics()?.mean, p.len())))
        .collect::<Result<_, LsqError>>()?;
    let mut norms: Vec<f64> = means.iter().map(|(m, _)| m.norm()).collect();
    norms.sort_by(f64::total_cmp);
    let median = norms.get(norms.len() / 2).copied().unwrap_or(0.0);
    let center = if (0.5 * reference_magnitude..=1.5 * reference_magnitude).contains(&median) {
        Vector3::zeros()
    } else {
        let lo = means
            .iter()
            .fold(Vector3::repeat(f64::INFINITY), |a, (m, _)| a.inf(m));
        let hi = means
            .iter()
            .fold(Vector3::repeat(f64::NEG_INFINITY), |a, (m, _)| a.sup(m));
        (lo + hi) / 2.0
    };
    let mut chosen: [Option<usize>; 6] = [None; 6];
    let mut again = Vec::new();
    let mut warnings = Vec::new();
    for (i, (m, _)) in means.iter().enumerate() {
        let d = m - center;
        // A pose the user named after its face (`x_p`, `z down`) is that face.
        let face = SpsFace::from_label(&poses[i].label)
            .or_else(|| SpsFace::from_direction(&d, tolerance_deg));
        match face {
            None => warnings.push(Warning::PoseLeftOut {
                label: poses[i].label.clone(),
                reason: format!("its mean direction matches no table-2 face within {tolerance_deg} deg (an edge or corner?)"),
            }),
            Some(face) => {
                let slot = &mut chosen[face as usize];
                match *slot {
                    None => *slot = Some(i),
                    Some(j) => {
                        again.push((face, i));
                        warnings.push(Warning::DuplicateFace {
                            face,
                            first: poses[j].label.clone(),
                            again: poses[i].label.clone(),
                        });
                    }
                }
            }
        }
    }
    let missing: Vec<SpsFace> = SpsFace::ALL
        .into_iter()
        .filter(|f| chosen[*f as usize].is_none())
        .collect();
    if !missing.is_empty() {
        return Err(LsqError::MissingFaces { missing });
    }
    let pose_of_face = chosen.map(|c| c.unwrap_or(usize::MAX));
    Ok(FaceMatch {
        pose_of_face,
        again,
        warnings,
    })
}

/// The six table-2 poses of a session, as SPS and RLS use them.
pub(crate) struct SixFaces<'a> {
    /// The poses of the faces: one per face in table-2 order, then the faces recorded again.
    pub used: Vec<&'a StaticPose>,
    /// Which pose matched which face.
    pub faces: Vec<(SpsFace, String)>,
    /// The reference specific force of each face.
    pub refs: Vec<Vector3<f64>>,
    /// Poses left out, duplicates.
    pub warnings: Vec<Warning>,
}

/// Validates the setup and poses and matches the six faces (shared by SPS and RLS).
pub(crate) fn six_faces<'a>(
    poses: &'a [StaticPose],
    setup: &super::Setup<'_>,
    tolerance_deg: f64,
) -> Result<SixFaces<'a>, LsqError> {
    setup.validate()?;
    super::validate_poses(poses)?;
    let matched = match_faces(poses, setup.reference_magnitude, tolerance_deg)?;
    let all: Vec<(SpsFace, usize)> = SpsFace::ALL
        .iter()
        .copied()
        .zip(matched.pose_of_face)
        .chain(matched.again.iter().copied())
        .collect();
    let used: Vec<&StaticPose> = all.iter().map(|&(_, i)| &poses[i]).collect();
    let faces = all
        .iter()
        .map(|&(f, i)| (f, poses[i].label.clone()))
        .collect();
    let refs = all
        .iter()
        .map(|(f, _)| f.reference(setup.reference_magnitude))
        .collect();
    Ok(SixFaces {
        used,
        faces,
        refs,
        warnings: matched.warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raw_counts_match_after_offset_removal() {
        // 33000 counts of offset, 415 counts per m/s^2.
        let off = Vector3::new(33_124.0, 33_275.0, 32_364.0);
        // Given out of face order, so that returning the input order fails.
        let order = [3, 0, 5, 1, 4, 2];
        let poses: Vec<StaticPose> = order
            .iter()
            .map(|&k| {
                let f = SpsFace::ALL[k];
                StaticPose::new(format!("{f}"), vec![off + f.reference(9.81) * 415.0])
            })
            .collect();
        let m = match_faces(&poses, 9.81, 15.0).unwrap();
        // Face k is at the position where `order` holds k.
        assert_eq!(m.pose_of_face, [1, 3, 5, 0, 4, 2]);
    }

    #[test]
    fn missing_face_is_named() {
        let poses: Vec<StaticPose> = SpsFace::ALL[..5]
            .iter()
            .map(|f| StaticPose::new(format!("{f}"), vec![f.reference(9.81)]))
            .collect();
        let err = match_faces(&poses, 9.81, 15.0).unwrap_err();
        assert_eq!(
            err,
            LsqError::MissingFaces {
                missing: vec![SpsFace::ZDown]
            }
        );
        assert!(err.to_string().contains("pose 6 (Z down)"), "{err}");
    }

    #[test]
    fn a_face_recorded_twice_is_kept_twice() {
        let mut poses: Vec<StaticPose> = SpsFace::ALL
            .iter()
            .map(|f| StaticPose::new(format!("{f}"), vec![f.reference(9.81); 2]))
            .collect();
        poses.push(StaticPose::new(
            "again",
            vec![SpsFace::XUp.reference(9.81); 5],
        ));
        let m = match_faces(&poses, 9.81, 15.0).unwrap();
        assert_eq!(m.pose_of_face[0], 0);
        assert_eq!(m.again, vec![(SpsFace::XUp, 6)]);
        assert!(matches!(&m.warnings[0], Warning::DuplicateFace { again, .. } if again == "again"));
    }
}
