//! CDR framing of ROS 2 messages: a 4-byte encapsulation header (representation id, options)
//! before the body, whose alignment counts from the end of that header.

use crate::io::ros::wire::{Decoder, Dialect, WireError};

/// Representation ids: plain CDR big- and little-endian. (Parameter-list CDR is not used by
/// ROS 2 for these messages.)
pub const CDR_BE: [u8; 2] = [0x00, 0x00];
pub const CDR_LE: [u8; 2] = [0x00, 0x01];

/// A decoder positioned at the start of the CDR body.
pub fn decoder(data: &[u8]) -> Result<Decoder<'_>, WireError> {
    if data.len() < 4 {
        return Err(WireError::NoEncapsulation { len: data.len() });
    }
    let big_endian = match [data[0], data[1]] {
        CDR_BE => true,
        CDR_LE => false,
        id => return Err(WireError::UnsupportedRepresentation { id }),
    };
    Ok(Decoder::new(data, 4, Dialect::Cdr { big_endian }))
}
