//! SpiRob logarithmic-spiral body design (SpiRobs paper, equations 1-8): a leaf crate used by the design tool and by the simulator.
