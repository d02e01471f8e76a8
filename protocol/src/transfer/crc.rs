//! CRC-16/CCITT-FALSE: polynomial 0x1021, initial value 0xFFFF, no reflection, no final xor
//! (catalogued as CRC-16/IBM-3740); the check value of "123456789" is 0x29B1.

/// The CRC parameters, as the `crc` crate catalogues them.
pub const CRC16_CCITT_FALSE: crc::Crc<u16> = crc::Crc::<u16>::new(&crc::CRC_16_IBM_3740);

/// CRC of one contiguous buffer.
pub fn crc16(data: &[u8]) -> u16 {
    CRC16_CCITT_FALSE.checksum(data)
}

#[cfg(test)]
mod tests {
    #[test]
    fn check_value() {
        assert_eq!(super::crc16(b"123456789"), 0x29B1);
        assert_eq!(super::crc16(b""), 0xFFFF);
    }
}
