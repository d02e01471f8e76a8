//! The independent watchdog (RM0090 §21) on the ~32 kHz LSI: once started it cannot be stopped; the
//! board loop feeds it from the control tick, so a loop that stops ticking resets the board.

use crate::reg::{wait, Reg};

const IWDG: usize = 0x4000_3000;
const KR: Reg = Reg::at(IWDG, 0x00);
const PR: Reg = Reg::at(IWDG, 0x04);
const RLR: Reg = Reg::at(IWDG, 0x08);
const SR: Reg = Reg::at(IWDG, 0x0C);
const KEY_UNLOCK: u32 = 0x5555;
const KEY_FEED: u32 = 0xAAAA;
const KEY_START: u32 = 0xCCCC;
/// DBGMCU_APB1_FZ: DBG_IWDG_STOP, so that a debugger halting the core does not get it reset.
const DBGMCU_APB1_FZ: Reg = Reg::at(0xE004_2000, 0x08);
const DBG_IWDG_STOP: u32 = 1 << 12;

/// Prescaler /8: 4 kHz at the nominal 32 kHz LSI.
const PR_DIV8: u32 = 1;
/// Counts per millisecond at /8 and 32 kHz.
const COUNTS_PER_MS: u32 = 4;

/// The started watchdog.
pub struct Iwdg(());

impl Iwdg {
    /// Starts the watchdog with `timeout_ms` at the nominal LSI (17-47 kHz over temperature: the
    /// real timeout is 0.7x-1.9x this). At most 1023 ms.
    pub fn start(timeout_ms: u32) -> Iwdg {
        DBGMCU_APB1_FZ.modify(0, DBG_IWDG_STOP);
        KR.write(KEY_START);
        KR.write(KEY_UNLOCK);
        PR.write(PR_DIV8);
        RLR.write((timeout_ms * COUNTS_PER_MS).clamp(1, 0xFFF));
        // PVU/RVU: the new values reach the LSI domain within a few LSI cycles.
        let _ = wait(100_000, || SR.is(0b11, 0));
        KR.write(KEY_FEED);
        Iwdg(())
    }

    /// Reloads the counter.
    pub fn feed(&mut self) {
        KR.write(KEY_FEED);
    }
}
