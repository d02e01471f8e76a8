//! bxCAN (RM0090 §32): CAN1 (master, owns the 28 filter banks) and CAN2 (slave, banks from 14 on).
//!
//! - 1 Mbit/s on the 45 MHz APB1 with [`board_support::can::ONE_MBIT_AT_45_MHZ`] (checked exact here).
//! - TXFP: the three transmit mailboxes leave in request order, so frames with the same identifier
//!   (a multi-frame transfer) stay in FIFO order; ABOM: automatic bus-off recovery; automatic
//!   retransmission on.
//! - Receive FIFO 0 only; remote frames are dropped.

use crate::rcc::RCC_APB1ENR;
use crate::reg::{wait, Reg};
use board_support::board::CanPort;
use board_support::can::{BitTiming, ExtFilter, TimingError};
use cell_firmware::io::TxFull;
use cell_protocol::frame::{CanFrame, CanId};

/// One of the two controllers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Controller {
    /// CAN1 at 0x4000_6400.
    Can1,
    /// CAN2 at 0x4000_6800.
    Can2,
}

impl Controller {
    const fn base(self) -> usize {
        match self {
            Controller::Can1 => 0x4000_6400,
            Controller::Can2 => 0x4000_6800,
        }
    }
}

const CAN1: usize = 0x4000_6400;
const MCR: usize = 0x000;
const MSR: usize = 0x004;
const TSR: usize = 0x008;
const RF0R: usize = 0x00C;
const ESR: usize = 0x018;
const BTR: usize = 0x01C;
const TI0R: usize = 0x180;
const RI0R: usize = 0x1B0;
const FMR: Reg = Reg::at(CAN1, 0x200);
const FM1R: Reg = Reg::at(CAN1, 0x204);
const FS1R: Reg = Reg::at(CAN1, 0x20C);
const FFA1R: Reg = Reg::at(CAN1, 0x214);
const FA1R: Reg = Reg::at(CAN1, 0x21C);
const FILTER_BANKS: usize = 0x240;

const MCR_INRQ: u32 = 1 << 0;
const MCR_SLEEP: u32 = 1 << 1;
const MCR_TXFP: u32 = 1 << 2;
const MCR_NART: u32 = 1 << 4;
const MCR_ABOM: u32 = 1 << 6;
const MCR_TTCM: u32 = 1 << 7;
const MSR_INAK: u32 = 1 << 0;
const MSR_SLAK: u32 = 1 << 1;
const TSR_TME_SHIFT: u32 = 26;
const TSR_CODE_SHIFT: u32 = 24;
const RF0R_FMP: u32 = 0b11;
const RF0R_FOVR: u32 = 1 << 4;
const RF0R_RFOM: u32 = 1 << 5;
const ID_IDE: u32 = 1 << 2;
const ID_RTR: u32 = 1 << 1;
const TIR_TXRQ: u32 = 1 << 0;
const FMR_FINIT: u32 = 1 << 0;
const APB1ENR_CAN1EN: u32 = 1 << 25;
const APB1ENR_CAN2EN: u32 = 1 << 26;

/// The first filter bank of CAN2 (CAN2SB); banks below are CAN1's.
pub const CAN2_FIRST_BANK: usize = 14;

/// Polls of the init-mode handshakes. Leaving init mode waits for 11 recessive bits on the bus; a
/// controller with no transceiver or bus stays in init, which [`BxCan::init`] reports.
const SPINS: u32 = 200_000;

/// Why a controller could not be set up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CanError {
    /// The timing does not give exactly 1 Mbit/s on this clock.
    Timing(TimingError),
    /// Did not enter initialisation mode.
    NoInit,
    /// Did not leave initialisation mode (no bus idle seen: transceiver or wiring).
    NoSync,
}

/// Counters of one controller.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CanStats {
    /// Frames handed to a mailbox.
    pub sent: u32,
    /// Frames read from FIFO 0.
    pub received: u32,
    /// FIFO 0 overruns seen.
    pub overruns: u32,
}

/// A running controller.
pub struct BxCan {
    which: Controller,
    stats: CanStats,
}

/// A frame in the bxCAN identifier-register layout: STID at 31..21 or EXID at 31..3, IDE at 2.
fn id_bits(id: CanId) -> u32 {
    match id {
        CanId::Standard(s) => u32::from(s & 0x7FF) << 21,
        CanId::Extended(e) => ((e & 0x1FFF_FFFF) << 3) | ID_IDE,
    }
}

impl BxCan {
    /// Clocks and starts `which` with `timing` on the APB1 clock `pclk_hz` (CAN2 also clocks CAN1,
    /// whose filter block it uses). The filters are set separately ([`set_filters`]).
    pub fn init(which: Controller, timing: BitTiming, pclk_hz: u32) -> Result<BxCan, CanError> {
        match timing.bitrate(pclk_hz) {
            Ok(1_000_000) => {}
            Ok(other) => return Err(CanError::Timing(TimingError::NotExact(pclk_hz, other))),
            Err(e) => return Err(CanError::Timing(e)),
        }
        RCC_APB1ENR.modify(0, APB1ENR_CAN1EN | APB1ENR_CAN2EN);
        let _ = RCC_APB1ENR.read();
        let c = BxCan {
            which,
            stats: CanStats::default(),
        };
        c.reg(MCR).modify(MCR_SLEEP, MCR_INRQ);
        if !wait(SPINS, || c.reg(MSR).is(MSR_INAK | MSR_SLAK, MSR_INAK)) {
            return Err(CanError::NoInit);
        }
        c.reg(MCR).modify(MCR_NART | MCR_TTCM, MCR_TXFP | MCR_ABOM);
        // Normal mode (LBKM, SILM clear).
        c.reg(BTR).write(timing.btr());
        c.reg(MCR).modify(MCR_INRQ, 0);
        if !wait(SPINS, || c.reg(MSR).is(MSR_INAK, 0)) {
            return Err(CanError::NoSync);
        }
        Ok(c)
    }

    fn reg(&self, offset: usize) -> Reg {
        Reg::at(self.which.base(), offset)
    }

    /// Counters.
    pub fn stats(&self) -> CanStats {
        self.stats
    }

    /// Transmit and receive error counters (ESR TEC, REC) and bus-off.
    pub fn errors(&self) -> (u8, u8, bool) {
        let esr = self.reg(ESR).read();
        ((esr >> 16) as u8, (esr >> 24) as u8, esr & (1 << 2) != 0)
    }
}

impl CanPort for BxCan {
    fn try_send(&mut self, frame: &CanFrame) -> Result<(), TxFull> {
        let tsr = self.reg(TSR).read();
        if (tsr >> TSR_TME_SHIFT) & 0b111 == 0 {
            return Err(TxFull);
        }
        // CODE: the number of the (an) empty mailbox when one is empty.
        let mailbox = ((tsr >> TSR_CODE_SHIFT) & 0b11).min(2) as usize;
        let base = TI0R + 0x10 * mailbox;
        let mut bytes = [0u8; 8];
        let data = frame.data();
        let n = data.len().min(8);
        if let (Some(dst), Some(src)) = (bytes.get_mut(..n), data.get(..n)) {
            dst.copy_from_slice(src);
        }
        let [b0, b1, b2, b3, b4, b5, b6, b7] = bytes;
        self.reg(base + 0x4).write(n as u32);
        self.reg(base + 0x8)
            .write(u32::from_le_bytes([b0, b1, b2, b3]));
        self.reg(base + 0xC)
            .write(u32::from_le_bytes([b4, b5, b6, b7]));
        self.reg(base).write(id_bits(frame.id()) | TIR_TXRQ);
        self.stats.sent = self.stats.sent.wrapping_add(1);
        Ok(())
    }

    fn try_recv(&mut self) -> Option<CanFrame> {
        loop {
            let rf0r = self.reg(RF0R).read();
            if rf0r & RF0R_FOVR != 0 {
                self.stats.overruns = self.stats.overruns.wrapping_add(1);
                self.reg(RF0R).write(RF0R_FOVR);
            }
            if rf0r & RF0R_FMP == 0 {
                return None;
            }
            let rir = self.reg(RI0R).read();
            let len = (self.reg(RI0R + 0x4).read() & 0xF).min(8) as usize;
            let lo = self.reg(RI0R + 0x8).read().to_le_bytes();
            let hi = self.reg(RI0R + 0xC).read().to_le_bytes();
            self.reg(RF0R).write(RF0R_RFOM);
            if rir & ID_RTR != 0 {
                continue;
            }
            let id = if rir & ID_IDE != 0 {
                CanId::Extended(rir >> 3)
            } else {
                CanId::Standard((rir >> 21) as u16)
            };
            let [a, b, c, d] = lo;
            let [e, f, g, h] = hi;
            let bytes = [a, b, c, d, e, f, g, h];
            let frame = bytes.get(..len).and_then(|d| CanFrame::new(id, d).ok());
            if let Some(frame) = frame {
                self.stats.received = self.stats.received.wrapping_add(1);
                return Some(frame);
            }
        }
    }
}

/// A 32-bit mask bank for 11-bit data frames with `(id & mask) == (value & mask)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StdFilter {
    /// Identifier bits to match.
    pub value: u16,
    /// Which bits matter.
    pub mask: u16,
}

/// The GM6020 feedback identifiers 0x205..=0x20B (and the rest of 0x200..=0x20F) on the motor bus.
pub const GM6020_FEEDBACK: StdFilter = StdFilter {
    value: 0x200,
    mask: 0x7F0,
};

/// Sets the filter banks: `motor` banks for CAN1 from bank 0, `cell` banks for CAN2 from
/// [`CAN2_FIRST_BANK`]; all 32-bit mask mode, to FIFO 0, data frames only, of the right identifier
/// length. Banks beyond those given are left inactive. At most 14 of each.
pub fn set_filters(motor: &[StdFilter], cell: &[ExtFilter]) {
    FMR.write(((CAN2_FIRST_BANK as u32) << 8) | FMR_FINIT);
    FA1R.write(0);
    let mut active = 0u32;
    let mut bank = |i: usize, id: u32, mask: u32| {
        let r = FILTER_BANKS + 8 * i;
        Reg::at(CAN1, r).write(id);
        Reg::at(CAN1, r + 4).write(mask);
        active |= 1 << i;
    };
    for (i, f) in motor.iter().take(CAN2_FIRST_BANK).enumerate() {
        bank(
            i,
            id_bits(CanId::Standard(f.value)),
            id_bits(CanId::Standard(f.mask)) | ID_IDE | ID_RTR,
        );
    }
    for (i, f) in cell.iter().take(28 - CAN2_FIRST_BANK).enumerate() {
        bank(
            CAN2_FIRST_BANK + i,
            id_bits(CanId::Extended(f.value)),
            ((f.mask & 0x1FFF_FFFF) << 3) | ID_IDE | ID_RTR,
        );
    }
    FM1R.write(0); // mask mode
    FS1R.write(active); // 32-bit scale
    FFA1R.write(0); // FIFO 0
    FA1R.write(active);
    FMR.modify(FMR_FINIT, 0);
}
