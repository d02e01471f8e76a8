//! The control step's cost, as an image measures it and reports it on its console (semihosting under
//! QEMU), and as the simulator reads it back: one line format, written and parsed here.
//!
//! Under `qemu-system-arm -icount shift=0` one instruction takes exactly 1 ns of virtual time, so a
//! timer reading taken before and after the step, times the image's own calibration (instructions per
//! timer count, measured on a loop of known length), is an exact instruction count.

use core::fmt::{self, Write};

/// The prefix of a cost line: the whole tick (the control step and the encoding of what it sends on
/// the image's links, SLCAN under QEMU).
pub const PREFIX: &str = "tick-cost:";
/// The prefix of a control-step line: the firmware crate's tick alone (what runs unchanged on every
/// board, whatever its CAN controllers).
pub const STEP_PREFIX: &str = "step-cost:";

/// Running statistics of the instructions per control tick.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TickCost {
    /// Ticks measured.
    pub ticks: u64,
    /// Sum of their instruction counts.
    pub sum_insn: u64,
    /// The largest.
    pub max_insn: u32,
    /// The smallest (0 before the first tick).
    pub min_insn: u32,
}

impl TickCost {
    /// Records one tick.
    pub fn record(&mut self, insn: u32) {
        self.min_insn = if self.ticks == 0 {
            insn
        } else {
            self.min_insn.min(insn)
        };
        self.ticks += 1;
        self.sum_insn += u64::from(insn);
        self.max_insn = self.max_insn.max(insn);
    }

    /// Mean instructions per tick.
    pub fn mean_insn(&self) -> u32 {
        self.sum_insn
            .checked_div(self.ticks)
            .map_or(0, |m| m.min(u64::from(u32::MAX)) as u32)
    }

    /// Writes the cost line (without newline).
    pub fn write_line(&self, w: &mut impl Write) -> fmt::Result {
        self.write_line_as(PREFIX, w)
    }

    /// Writes the cost line with `prefix` ([`PREFIX`] or [`STEP_PREFIX`]).
    pub fn write_line_as(&self, prefix: &str, w: &mut impl Write) -> fmt::Result {
        write!(
            w,
            "{prefix} ticks={} mean_insn={} max_insn={} min_insn={}",
            self.ticks,
            self.mean_insn(),
            self.max_insn,
            self.min_insn
        )
    }

    /// Reads a cost line back (`None` when the line is not one).
    pub fn parse_line(line: &str) -> Option<TickCost> {
        Self::parse_line_as(PREFIX, line)
    }

    /// Reads a line written with `prefix` back.
    pub fn parse_line_as(prefix: &str, line: &str) -> Option<TickCost> {
        let rest = line.trim().strip_prefix(prefix)?;
        let mut c = TickCost::default();
        let mut mean = None;
        for field in rest.split_whitespace() {
            let (k, v) = field.split_once('=')?;
            match k {
                "ticks" => c.ticks = v.parse().ok()?,
                "mean_insn" => mean = Some(v.parse::<u64>().ok()?),
                "max_insn" => c.max_insn = v.parse().ok()?,
                "min_insn" => c.min_insn = v.parse().ok()?,
                _ => return None,
            }
        }
        c.sum_insn = mean? * c.ticks;
        Some(c)
    }
}

/// Converts timer counts to instructions with the calibration `calib_insn` instructions in
/// `calib_counts` counts (rounded to nearest).
pub fn counts_to_insn(counts: u32, calib_insn: u32, calib_counts: u32) -> u32 {
    if calib_counts == 0 {
        return 0;
    }
    ((u64::from(counts) * u64::from(calib_insn) + u64::from(calib_counts) / 2)
        / u64::from(calib_counts)) as u32
}
