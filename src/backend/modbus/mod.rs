//! Modbus TCP: the channel map ([`map`]), the client backend that drives a DAQ
//! ([`client::ModbusBackend`]), the emulator that serves a simulated rig under the same map
//! ([`emulator::Emulator`]) and the faults it injects ([`fault`]).

pub mod client;
pub mod daq_model;
pub mod emulator;
pub mod fault;
pub mod map;
pub mod map_file;

pub use client::ModbusBackend;
pub use daq_model::DaqModel;
pub use emulator::{Clocking, Emulator, EmulatorConfig, EmulatorSnapshot};
pub use fault::{Fault, FaultKind};
pub use map::{ChannelMap, MapError};
