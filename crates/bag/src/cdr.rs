//! Messages to and from the bytes rosbag2 stores: a CDR encapsulation header (`00 01 00 00`,
//! little-endian CDR) followed by the plain CDR body, exactly what RustDDS puts on the wire.

use byteorder::LittleEndian;
use serde::{de::DeserializeOwned, Serialize};

/// The encapsulation header of little-endian plain CDR.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    #[error("CDR data is {0} bytes, shorter than its 4-byte encapsulation header")]
    Short(usize),
    #[error("CDR encapsulation {0:02x?} is not little-endian plain CDR (00 01)")]
    Encapsulation([u8; 2]),
    #[error("CDR: {0}")]
    Codec(String),
}

/// Serialises a message the way a ROS 2 publisher does.
pub fn to_cdr<T: Serialize>(message: &T) -> Result<Vec<u8>, CdrError> {
    let mut out = Vec::with_capacity(64);
    out.extend_from_slice(&CDR_LE_HEADER);
    cdr_encoding::to_writer::<T, LittleEndian, _>(&mut out, message)
        .map_err(|e| CdrError::Codec(e.to_string()))?;
    Ok(out)
}

/// Reads a message from bag bytes (header included).
pub fn from_cdr<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, CdrError> {
    if bytes.len() < 4 {
        return Err(CdrError::Short(bytes.len()));
    }
    if bytes[0..2] != CDR_LE_HEADER[0..2] {
        return Err(CdrError::Encapsulation([bytes[0], bytes[1]]));
    }
    cdr_encoding::from_bytes::<T, LittleEndian>(&bytes[4..])
        .map(|(m, _)| m)
        .map_err(|e| CdrError::Codec(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use packing_msgs::geometry_msgs::{Point, Pose, PoseStamped, Quaternion};
    use packing_msgs::std_msgs::Header;

    #[test]
    fn pose_stamped_has_the_ros_layout_and_round_trips() {
        let m = PoseStamped {
            header: Header {
                stamp: packing_msgs::builtin_interfaces::Time { sec: 1, nanosec: 2 },
                frame_id: "w".into(),
            },
            pose: Pose {
                position: Point {
                    x: 1.0,
                    y: 2.0,
                    z: 3.0,
                },
                orientation: Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                    w: 1.0,
                },
            },
        };
        let bytes = to_cdr(&m).unwrap();
        // header 4 + sec 4 + nanosec 4 + strlen 4 + "w\0" 2 + pad to 8 (6) + 7 doubles.
        assert_eq!(&bytes[..4], &CDR_LE_HEADER);
        assert_eq!(&bytes[4..8], &1i32.to_le_bytes());
        assert_eq!(&bytes[12..16], &2u32.to_le_bytes());
        assert_eq!(&bytes[16..18], b"w\0");
        assert_eq!(bytes.len(), 4 + 14 + 2 + 56);
        assert_eq!(from_cdr::<PoseStamped>(&bytes).unwrap(), m);
        assert!(from_cdr::<PoseStamped>(&bytes[..2]).is_err());
        assert!(from_cdr::<PoseStamped>(&[0, 0, 0, 0, 1]).is_err());
    }
}
