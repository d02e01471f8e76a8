//! Volatile access to memory-mapped registers. A [`Reg`] is made only from the register addresses
//! this crate names (RM0090 memory map), so every access is to device memory of the STM32F427.

/// One 32-bit peripheral register.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Reg(usize);

impl Reg {
    /// The register at `base + offset`: callers pass a peripheral base and register offset of RM0090.
    pub(crate) const fn at(base: usize, offset: usize) -> Reg {
        Reg(base + offset)
    }

    pub(crate) fn read(self) -> u32 {
        // SAFETY: `self.0` is a 4-byte-aligned STM32F427 register address (see `at`); reading a
        // register has no effect on Rust-visible memory.
        unsafe { core::ptr::read_volatile(self.0 as *const u32) }
    }

    pub(crate) fn write(self, value: u32) {
        // SAFETY: as in `read`; the values written are the documented bit fields, and no register
        // this crate names aliases RAM.
        unsafe { core::ptr::write_volatile(self.0 as *mut u32, value) }
    }

    /// Clears the bits of `clear`, then sets those of `set`.
    pub(crate) fn modify(self, clear: u32, set: u32) {
        self.write((self.read() & !clear) | set);
    }

    /// Whether the bits of `mask` read as `value`.
    pub(crate) fn is(self, mask: u32, value: u32) -> bool {
        self.read() & mask == value
    }
}

/// Polls `done` at most `spins` times: the bounded wait every hardware handshake uses (no wait of
/// this firmware can hang; the watchdog resets a board whose clock or CAN never comes up).
pub(crate) fn wait(spins: u32, mut done: impl FnMut() -> bool) -> bool {
    for _ in 0..spins {
        if done() {
            return true;
        }
    }
    done()
}
