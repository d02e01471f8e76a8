//! The image's console (semihosting output on QEMU's stdout): kept for error messages, and its
//! `tick-cost:` and `step-cost:` lines read back ([`board_support::cost`]).

use board_support::cost::{TickCost, STEP_PREFIX};
use std::io::{BufRead, BufReader, Read};
use std::sync::Mutex;

/// Console lines kept.
const KEEP: usize = 200;

pub(super) struct Console {
    lines: std::collections::VecDeque<String>,
    pub(super) cost: Option<TickCost>,
    pub(super) step_cost: Option<TickCost>,
    echo: bool,
}

impl Console {
    pub(super) fn new(echo: bool) -> Console {
        Console {
            lines: Default::default(),
            cost: None,
            step_cost: None,
            echo,
        }
    }

    fn push(&mut self, line: String) {
        if let Some(c) = TickCost::parse_line(&line) {
            self.cost = Some(c);
        }
        if let Some(c) = TickCost::parse_line_as(STEP_PREFIX, &line) {
            self.step_cost = Some(c);
        }
        if self.echo {
            eprintln!("[qemu] {line}");
        }
        if self.lines.len() == KEEP {
            self.lines.pop_front();
        }
        self.lines.push_back(line);
    }

    pub(super) fn tail(&self, n: usize) -> Vec<String> {
        let skip = self.lines.len().saturating_sub(n);
        self.lines.iter().skip(skip).cloned().collect()
    }
}

/// Reads QEMU's stdout until it closes.
pub(super) fn read(out: impl Read, console: &Mutex<Console>) {
    for line in BufReader::new(out).lines() {
        let Ok(line) = line else { return };
        console.lock().unwrap_or_else(|p| p.into_inner()).push(line);
    }
}
