//! The fixed layout of `sensor_msgs/Imu`, decoded from its ROS 1 serialisation (packed,
//! little-endian) or ROS 2's CDR (a 4-byte encapsulation header, then fields aligned to
//! their size, little- or big-endian).
//!
//! ```text
//! std_msgs/Header header        ROS 1: uint32 seq, time stamp (uint32 sec, uint32 nsec), string frame_id
//!                               ROS 2: builtin_interfaces/Time stamp (int32 sec, uint32 nanosec), string frame_id
//! geometry_msgs/Quaternion orientation        4 float64
//! float64[9] orientation_covariance
//! geometry_msgs/Vector3 angular_velocity      3 float64   (rad/s)
//! float64[9] angular_velocity_covariance
//! geometry_msgs/Vector3 linear_acceleration   3 float64   (m/s^2)
//! float64[9] linear_acceleration_covariance
//! ```
//!
//! A string is a uint32 length and its bytes (in CDR the length counts a final NUL).

use imu_model::nalgebra::Vector3;

/// How a message is serialised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Encoding {
    /// ROS 1: packed little-endian.
    Ros1,
    /// ROS 2: CDR with its encapsulation header.
    Cdr,
}

/// What imu-calib takes from an Imu message.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ImuMessage {
    /// `header.stamp`, ns.
    pub stamp_ns: i64,
    /// `angular_velocity`, rad/s.
    pub angular_velocity: Vector3<f64>,
    /// `linear_acceleration`, m/s^2.
    pub linear_acceleration: Vector3<f64>,
}

/// Offsets from the first float64 (the orientation) of the two vectors.
const ANGULAR_VELOCITY: usize = (4 + 9) * 8;
const LINEAR_ACCELERATION: usize = ANGULAR_VELOCITY + (3 + 9) * 8;
/// Bytes from the orientation to the end of the message.
const FLOATS: usize = LINEAR_ACCELERATION + (3 + 9) * 8;

fn u32_at(b: &[u8], at: usize, big: bool) -> Option<u32> {
    let bytes: [u8; 4] = b.get(at..at + 4)?.try_into().ok()?;
    Some(if big {
        u32::from_be_bytes(bytes)
    } else {
        u32::from_le_bytes(bytes)
    })
}

fn vector_at(b: &[u8], at: usize, big: bool) -> Option<Vector3<f64>> {
    let f = |i: usize| -> Option<f64> {
        let bytes: [u8; 8] = b.get(at + 8 * i..at + 8 * i + 8)?.try_into().ok()?;
        Some(if big {
            f64::from_be_bytes(bytes)
        } else {
            f64::from_le_bytes(bytes)
        })
    };
    Some(Vector3::new(f(0)?, f(1)?, f(2)?))
}

/// Decodes an Imu message; `None` when the bytes are too short for the layout.
pub(crate) fn decode(encoding: Encoding, data: &[u8]) -> Option<ImuMessage> {
    let (body, big, sec, nsec, floats_at) = match encoding {
        Encoding::Ros1 => {
            let sec = i64::from(u32_at(data, 4, false)?);
            let nsec = i64::from(u32_at(data, 8, false)?);
            let len = u32_at(data, 12, false)? as usize;
            (data, false, sec, nsec, 16usize.checked_add(len)?)
        }
        Encoding::Cdr => {
            // Encapsulation: 0x00 0x00 CDR big-endian, 0x00 0x01 CDR little-endian.
            let big = match data.get(..2)? {
                [0, 0] => true,
                [0, 1] => false,
                _ => return None,
            };
            let body = data.get(4..)?;
            let sec = i64::from(u32_at(body, 0, big)? as i32);
            let nsec = i64::from(u32_at(body, 4, big)?);
            let len = u32_at(body, 8, big)? as usize;
            // The float64s align to 8 from the start of the body.
            let end = 12usize.checked_add(len)?;
            (body, big, sec, nsec, end.div_ceil(8) * 8)
        }
    };
    if body.len() < floats_at.checked_add(FLOATS)? || nsec >= 1_000_000_000 {
        return None;
    }
    Some(ImuMessage {
        stamp_ns: sec.checked_mul(1_000_000_000)?.checked_add(nsec)?,
        angular_velocity: vector_at(body, floats_at + ANGULAR_VELOCITY, big)?,
        linear_acceleration: vector_at(body, floats_at + LINEAR_ACCELERATION, big)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A message laid out by hand from the definition (not by the decoder's constants).
    fn ros1(frame: &str, sec: u32, nsec: u32, w: [f64; 3], a: [f64; 3]) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend(7u32.to_le_bytes()); // seq
        b.extend(sec.to_le_bytes());
        b.extend(nsec.to_le_bytes());
        b.extend((frame.len() as u32).to_le_bytes());
        b.extend(frame.as_bytes());
        let mut floats = vec![0.0, 0.0, 0.0, 1.0]; // orientation
        floats.extend([-1.0; 1]);
        floats.extend([0.0; 8]); // orientation_covariance
        floats.extend(w);
        floats.extend([0.0; 9]);
        floats.extend(a);
        floats.extend([0.0; 9]);
        for f in floats {
            b.extend(f.to_le_bytes());
        }
        b
    }

    fn cdr(big: bool, frame: &str, sec: i32, nsec: u32, w: [f64; 3], a: [f64; 3]) -> Vec<u8> {
        let mut b = vec![0, u8::from(!big), 0, 0];
        let u32b = |v: u32| {
            if big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            }
        };
        let mut body = Vec::new();
        body.extend(u32b(sec as u32));
        body.extend(u32b(nsec));
        body.extend(u32b(frame.len() as u32 + 1));
        body.extend(frame.as_bytes());
        body.push(0);
        while body.len() % 8 != 0 {
            body.push(0);
        }
        let mut floats = vec![0.0, 0.0, 0.0, 1.0];
        floats.extend([0.0; 9]);
        floats.extend(w);
        floats.extend([0.0; 9]);
        floats.extend(a);
        floats.extend([0.0; 9]);
        for f in floats {
            body.extend(if big {
                f.to_be_bytes()
            } else {
                f.to_le_bytes()
            });
        }
        b.extend(body);
        b
    }

    #[test]
    fn both_serialisations_decode_to_the_values_written() {
        let (w, a) = ([0.01, -0.02, 0.03], [0.1, 0.2, 9.81]);
        for frame in ["", "imu", "imu_link", "a_longer_frame_name"] {
            let m = decode(
                Encoding::Ros1,
                &ros1(frame, 1_700_000_000, 250_000_000, w, a),
            )
            .unwrap();
            assert_eq!(m.stamp_ns, 1_700_000_000_250_000_000);
            assert_eq!(
                (m.angular_velocity, m.linear_acceleration),
                (w.into(), a.into())
            );
            for big in [false, true] {
                let m = decode(Encoding::Cdr, &cdr(big, frame, 12, 5, w, a)).unwrap();
                assert_eq!(m.stamp_ns, 12_000_000_005);
                assert_eq!(
                    (m.angular_velocity, m.linear_acceleration),
                    (w.into(), a.into())
                );
            }
        }
    }

    #[test]
    fn short_or_foreign_bytes_are_not_an_imu_message() {
        let m = ros1("imu", 1, 2, [0.0; 3], [0.0; 3]);
        assert!(decode(Encoding::Ros1, &m[..m.len() - 1]).is_none());
        assert!(decode(Encoding::Ros1, &[]).is_none());
        let c = cdr(false, "imu", 1, 2, [0.0; 3], [0.0; 3]);
        assert!(decode(Encoding::Cdr, &c[..c.len() - 8]).is_none());
        let mut bad = c.clone();
        bad[1] = 7; // not a CDR encapsulation
        assert!(decode(Encoding::Cdr, &bad).is_none());
        // A frame_id length beyond the message.
        let mut long = m.clone();
        long[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(decode(Encoding::Ros1, &long).is_none());
    }
}
