//! Host-side CAN transports behind one Bus trait: SocketCAN, socketcand over TCP, in-memory.
