//! CAN frames as every layer above the controller sees them: classic (up to 8 data bytes) or FD (up to
//! 64), with an 11-bit (motor bus) or 29-bit (cell bus) identifier. Fixed size, no heap.

/// A CAN identifier.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CanId {
    /// 11-bit identifier (the GM6020 motor bus).
    Standard(u16),
    /// 29-bit identifier (the cell bus).
    Extended(u32),
}

impl CanId {
    /// A validated 11-bit identifier.
    pub fn standard(raw: u16) -> Result<CanId, FrameError> {
        if raw > 0x7FF {
            return Err(FrameError::IdOutOfRange(u32::from(raw)));
        }
        Ok(CanId::Standard(raw))
    }

    /// A validated 29-bit identifier.
    pub fn extended(raw: u32) -> Result<CanId, FrameError> {
        if raw > 0x1FFF_FFFF {
            return Err(FrameError::IdOutOfRange(raw));
        }
        Ok(CanId::Extended(raw))
    }

    /// The raw value.
    pub fn raw(self) -> u32 {
        match self {
            CanId::Standard(v) => u32::from(v),
            CanId::Extended(v) => v,
        }
    }

    /// A key whose numeric order is the arbitration order on the wire (lower wins): the 11 base bits,
    /// then SRR and IDE (recessive in extended frames, so a standard frame beats an extended one with the
    /// same base), then the 18 extension bits. Remote frames are not used on the cell bus.
    pub fn arbitration_key(self) -> u32 {
        match self {
            CanId::Standard(v) => u32::from(v) << 20,
            CanId::Extended(v) => ((v >> 18) << 20) | (0b11 << 18) | (v & 0x3_FFFF),
        }
    }
}

/// Why bytes are not a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum FrameError {
    /// The identifier does not fit its format.
    IdOutOfRange(u32),
    /// More data than the frame format carries (8 classic, 64 FD).
    DataTooLong(usize),
    /// An FD length that no DLC encodes (valid: 0-8, 12, 16, 20, 24, 32, 48, 64).
    InvalidFdLength(usize),
}

impl core::fmt::Display for FrameError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            FrameError::IdOutOfRange(raw) => write!(f, "CAN identifier {raw:#x} out of range"),
            FrameError::DataTooLong(n) => write!(f, "{n} data bytes do not fit the frame"),
            FrameError::InvalidFdLength(n) => write!(f, "{n} bytes is not a CAN FD frame length"),
        }
    }
}

/// The largest data field of any frame (CAN FD).
pub const MAX_DATA_LEN: usize = 64;

/// CAN FD data lengths, indexed by DLC.
pub const FD_LENGTHS: [usize; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64];

/// The smallest CAN FD length that holds `n` bytes, or `None` above 64.
pub fn fd_length_for(n: usize) -> Option<usize> {
    FD_LENGTHS.iter().copied().find(|&l| l >= n)
}

/// A CAN frame (data frame; remote frames are not used).
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct CanFrame {
    id: CanId,
    fd: bool,
    len: u8,
    data: [u8; MAX_DATA_LEN],
}

impl CanFrame {
    /// A classic frame with up to 8 data bytes.
    pub fn new(id: CanId, data: &[u8]) -> Result<CanFrame, FrameError> {
        if data.len() > 8 {
            return Err(FrameError::DataTooLong(data.len()));
        }
        Ok(Self::build(id, false, data))
    }

    /// A classic frame with exactly 8 data bytes (cannot fail).
    pub fn classic8(id: CanId, data: [u8; 8]) -> CanFrame {
        Self::build(id, false, &data)
    }

    /// A CAN FD frame; the length must be one a DLC encodes.
    pub fn new_fd(id: CanId, data: &[u8]) -> Result<CanFrame, FrameError> {
        if data.len() > MAX_DATA_LEN {
            return Err(FrameError::DataTooLong(data.len()));
        }
        if !FD_LENGTHS.contains(&data.len()) {
            return Err(FrameError::InvalidFdLength(data.len()));
        }
        Ok(Self::build(id, true, data))
    }

    fn build(id: CanId, fd: bool, data: &[u8]) -> CanFrame {
        let mut buf = [0u8; MAX_DATA_LEN];
        buf[..data.len()].copy_from_slice(data);
        CanFrame {
            id,
            fd,
            len: data.len() as u8,
            data: buf,
        }
    }

    /// The identifier.
    pub fn id(&self) -> CanId {
        self.id
    }

    /// Whether this is a CAN FD frame.
    pub fn is_fd(&self) -> bool {
        self.fd
    }

    /// The data bytes.
    pub fn data(&self) -> &[u8] {
        &self.data[..usize::from(self.len)]
    }
}

impl core::fmt::Debug for CanFrame {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.id {
            CanId::Standard(v) => write!(f, "{v:03X}")?,
            CanId::Extended(v) => write!(f, "{v:08X}")?,
        }
        write!(f, "{}", if self.fd { "##" } else { "#" })?;
        for b in self.data() {
            write!(f, "{b:02X}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_are_checked() {
        let id = CanId::standard(0x123).unwrap();
        assert!(CanFrame::new(id, &[0; 8]).is_ok());
        assert_eq!(CanFrame::new(id, &[0; 9]), Err(FrameError::DataTooLong(9)));
        assert_eq!(
            CanFrame::new_fd(id, &[0; 9]),
            Err(FrameError::InvalidFdLength(9))
        );
        assert!(CanFrame::new_fd(id, &[0; 12]).is_ok());
        assert_eq!(
            CanFrame::new_fd(id, &[0; 65]),
            Err(FrameError::DataTooLong(65))
        );
        assert_eq!(CanId::standard(0x800), Err(FrameError::IdOutOfRange(0x800)));
        assert_eq!(
            CanId::extended(1 << 29),
            Err(FrameError::IdOutOfRange(1 << 29))
        );
        assert_eq!(fd_length_for(13), Some(16));
        assert_eq!(fd_length_for(65), None);
    }

    #[test]
    fn standard_wins_over_extended_with_the_same_base() {
        let std_id = CanId::Standard(0x100);
        let ext_id = CanId::Extended(0x100 << 18);
        assert!(std_id.arbitration_key() < ext_id.arbitration_key());
        // but a lower extended base beats a higher standard id
        let ext_low = CanId::Extended(0x0FF << 18 | 0x3_FFFF);
        assert!(ext_low.arbitration_key() < std_id.arbitration_key());
        // and among extended ids the order is the numeric order
        assert!(CanId::Extended(5).arbitration_key() < CanId::Extended(6).arbitration_key());
    }
}
