//! Software boards and physics for the cell, the virtual CAN bus, and QEMU attachment.
