//! CDR as ROS 2 puts it on the wire and in bags: a 4-byte encapsulation header, then the
//! message (little endian when we write; either order when we read).
use serde::de::DeserializeOwned;
use serde::Serialize;

/// Why bytes are not a message.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    #[error("no CDR encapsulation header")]
    NoHeader,
    #[error(transparent)]
    Encoding(#[from] cdr_encoding::Error),
}

/// `message` with the little-endian encapsulation header, as RustDDS, rmw_zenoh and
/// rosbag2 carry it.
pub fn to_cdr<T: Serialize>(message: &T) -> Result<Vec<u8>, CdrError> {
    let mut bytes = vec![0x00, 0x01, 0x00, 0x00];
    bytes.extend(cdr_encoding::to_vec::<T, byteorder::LittleEndian>(message)?);
    Ok(bytes)
}

/// The message in `bytes`, in the byte order its header names.
pub fn from_cdr<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, CdrError> {
    let (message, _) = match bytes {
        [0x00, 0x01, _, _, body @ ..] => {
            cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(body)?
        }
        [0x00, 0x00, _, _, body @ ..] => cdr_encoding::from_bytes::<T, byteorder::BigEndian>(body)?,
        _ => return Err(CdrError::NoHeader),
    };
    Ok(message)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_message_comes_back_from_either_byte_order() {
        let bytes = to_cdr(&(7u32, -2.5f64)).unwrap();
        assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
        assert_eq!(from_cdr::<(u32, f64)>(&bytes).unwrap(), (7, -2.5));
        let mut big = vec![0x00, 0x00, 0x00, 0x00];
        big.extend(cdr_encoding::to_vec::<u32, byteorder::BigEndian>(&9).unwrap());
        assert_eq!(from_cdr::<u32>(&big).unwrap(), 9);
        assert!(matches!(from_cdr::<u32>(&[1, 2]), Err(CdrError::NoHeader)));
    }
}
