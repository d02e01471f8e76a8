//! Hardware behind a tiny trait: somewhere to put outgoing frames (a bxCAN mailbox and its software
//! queue on the board, a queue in the simulator and in tests). Incoming frames are handed to the board
//! logic's `on_*_frame` methods by whoever receives them.

use cell_protocol::frame::CanFrame;

/// The transmit queue is full; the frame was not taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TxFull;

/// A place to send frames to, in FIFO order.
pub trait CanTx {
    /// Queues one frame.
    fn transmit(&mut self, frame: &CanFrame) -> Result<(), TxFull>;
}

/// A fixed-capacity FIFO of frames: the software transmit queue of a board, and a test double.
#[derive(Clone)]
pub struct FrameQueue<const N: usize> {
    frames: [Option<CanFrame>; N],
    head: usize,
    len: usize,
}

impl<const N: usize> Default for FrameQueue<N> {
    fn default() -> Self {
        FrameQueue {
            frames: [None; N],
            head: 0,
            len: 0,
        }
    }
}

impl<const N: usize> FrameQueue<N> {
    /// Takes the oldest frame.
    pub fn pop(&mut self) -> Option<CanFrame> {
        if self.len == 0 || N == 0 {
            return None;
        }
        let f = self.frames.get_mut(self.head).and_then(Option::take);
        self.head = (self.head + 1) % N;
        self.len -= 1;
        f
    }

    /// Frames waiting.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether none are waiting.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl<const N: usize> CanTx for FrameQueue<N> {
    fn transmit(&mut self, frame: &CanFrame) -> Result<(), TxFull> {
        if self.len >= N {
            return Err(TxFull);
        }
        let at = (self.head + self.len) % N;
        match self.frames.get_mut(at) {
            Some(slot) => {
                *slot = Some(*frame);
                self.len += 1;
                Ok(())
            }
            None => Err(TxFull),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cell_protocol::frame::CanId;

    #[test]
    fn fifo_with_capacity() {
        let mut q: FrameQueue<2> = FrameQueue::default();
        let f = |b: u8| CanFrame::new(CanId::Standard(1), &[b]).unwrap();
        assert!(q.transmit(&f(1)).is_ok());
        assert!(q.transmit(&f(2)).is_ok());
        assert_eq!(q.transmit(&f(3)), Err(TxFull));
        assert_eq!(q.pop(), Some(f(1)));
        assert!(q.transmit(&f(3)).is_ok());
        assert_eq!(q.pop(), Some(f(2)));
        assert_eq!(q.pop(), Some(f(3)));
        assert_eq!(q.pop(), None);
    }
}
