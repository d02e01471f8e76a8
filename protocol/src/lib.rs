//! The cell bus wire: CAN ID layout, postcard messages, multi-frame transfers, DJI GM6020 codec, bus load.
