//! The SpiRob station in lockstep: calibrate, place an object, grasp it (or touch it and retract),
//! with the ground truth recorded beside what the board reports.

use crate::boards::spirob::{RigError, SpirobSimBoard, Truth};
use cell_firmware::io::FrameQueue;
use cell_physics::spirob_station::StationParams;
use cell_protocol::id::{Destination, NodeId};
use cell_protocol::msg::{
    CommandAck, Message, SimCommand, SpirobCommand, SpirobState, SpirobTelemetry, TimeSync,
};
use cell_protocol::node::{Receiver, Sender, DEFAULT_TRANSFER_TIMEOUT_US};
use cell_protocol::transfer::Mtu;

/// The board's node id in scenarios.
pub const BOARD: u8 = 10;

/// One millisecond of a run: what the board said and what really happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t_s: f64,
    /// The controller's state.
    pub state: SpirobState,
    /// Its contact flag.
    pub contact: bool,
    /// Measured (noisy) currents, left and right, A.
    pub current_a: [f64; 2],
    /// Ground truth.
    pub truth: Truth,
}

/// A board and a scripted host in lockstep.
pub struct Lockstep {
    /// The board.
    pub board: SpirobSimBoard,
    host: Sender,
    rx: Receiver<8>,
    out: FrameQueue<256>,
    now_us: u64,
    /// Every millisecond so far.
    pub samples: Vec<Sample>,
    /// Telemetry received (time, message).
    pub telemetry: Vec<(f64, SpirobTelemetry)>,
    /// Acknowledgements received.
    pub acks: Vec<CommandAck>,
    /// Other messages received (heartbeats, faults, param replies).
    pub other: Vec<(f64, Message)>,
}

impl Lockstep {
    /// A fresh station with the given physics.
    pub fn new(params: StationParams) -> Result<Lockstep, RigError> {
        let node = NodeId::new(BOARD).unwrap_or(NodeId::HOST);
        Ok(Lockstep {
            board: SpirobSimBoard::new(node, NodeId::HOST, params)?,
            host: Sender::new(NodeId::HOST, Mtu::Classic),
            rx: Receiver::new(Some(NodeId::HOST), DEFAULT_TRANSFER_TIMEOUT_US),
            out: FrameQueue::default(),
            now_us: 0,
            samples: Vec::new(),
            telemetry: Vec::new(),
            acks: Vec::new(),
            other: Vec::new(),
        })
    }

    /// Simulated time, s.
    pub fn t_s(&self) -> f64 {
        self.now_us as f64 * 1e-6
    }

    /// The host sends a message to the board.
    pub fn send(&mut self, msg: Message) -> Result<(), RigError> {
        let mut buf = [0u8; cell_protocol::msg::MAX_PAYLOAD_LEN];
        let dest = Destination::Node(NodeId::new(BOARD).unwrap_or(NodeId::HOST));
        let frames: Vec<_> = match self.host.send(&msg, dest, &mut buf) {
            Ok(f) => f.collect(),
            Err(_) => Vec::new(),
        };
        for f in frames {
            self.board.on_cell_frame(&f, self.now_us, &mut self.out)?;
        }
        Ok(())
    }

    /// Sends a SpiRob command.
    pub fn command(&mut self, cmd: SpirobCommand) -> Result<(), RigError> {
        self.send(Message::SpirobCommand(cmd))
    }

    /// Runs `ms` milliseconds (the host keeps the board alive with time sync at 100 Hz).
    pub fn run_ms(&mut self, ms: u64) -> Result<(), RigError> {
        for _ in 0..ms {
            if self.now_us.is_multiple_of(10_000) {
                self.send(Message::TimeSync(TimeSync {
                    host_time_us: self.now_us as u32,
                }))?;
            }
            self.board.step_1ms(self.now_us, &mut self.out)?;
            while let Some(f) = self.out.pop() {
                if let Ok(Some(r)) = self.rx.accept(&f, self.now_us) {
                    match r.message {
                        Message::SpirobTelemetry(t) => self.telemetry.push((self.t_s(), t)),
                        Message::CommandAck(a) => self.acks.push(a),
                        m => self.other.push((self.t_s(), m)),
                    }
                }
            }
            let st = self.board.rig.station();
            self.samples.push(Sample {
                t_s: self.t_s(),
                state: self.board.controller.state(),
                contact: self.board.controller.contact(),
                current_a: [
                    st.motor(spirob_design::Side::Left).current_measured_a,
                    st.motor(spirob_design::Side::Right).current_measured_a,
                ],
                truth: self.board.rig.truth(),
            });
            self.now_us += 1000;
        }
        Ok(())
    }

    /// Runs until the board is in `state` (true) or `timeout_ms` passed (false).
    pub fn run_until(&mut self, state: SpirobState, timeout_ms: u64) -> Result<bool, RigError> {
        for _ in 0..timeout_ms {
            if self.board.controller.state() == state {
                return Ok(true);
            }
            self.run_ms(1)?;
        }
        Ok(self.board.controller.state() == state)
    }

    /// The calibration procedure of the paper: empty workspace, pack, reach without contact, back.
    /// Returns the threshold (A).
    pub fn calibrate(&mut self) -> Result<Option<f32>, RigError> {
        self.send(Message::SimControl(SimCommand::ClearObjects))?;
        self.run_ms(20)?;
        self.command(SpirobCommand::Pack)?;
        self.run_ms(300)?;
        self.command(SpirobCommand::Calibrate)?;
        self.run_ms(5)?;
        self.run_until(SpirobState::Packing, 10_000)?;
        self.run_ms(300)?;
        Ok(self.board.controller.contact_threshold_a())
    }

    /// Places an object (fixed) of `diameter_m` and lets the body settle packed.
    pub fn place(&mut self, diameter_m: f64, mass_kg: f64, fixed: bool) -> Result<(), RigError> {
        self.send(Message::SimControl(SimCommand::PlaceObject {
            diameter_um: (diameter_m * 1e6) as u32,
            mass_mg: (mass_kg * 1e6) as u32,
            fixed,
        }))?;
        self.command(SpirobCommand::Pack)?;
        self.run_ms(300)
    }

    /// Time of the first sample where the truth shows contact above `level_n`, s.
    pub fn first_touch_s(&self, level_n: f64) -> Option<f64> {
        self.samples
            .iter()
            .find(|s| s.truth.contact_normal_n > level_n)
            .map(|s| s.t_s)
    }

    /// Time the board first reported contact, s.
    pub fn detected_s(&self) -> Option<f64> {
        self.samples.iter().find(|s| s.contact).map(|s| s.t_s)
    }
}
