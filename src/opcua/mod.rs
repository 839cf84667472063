//! The running face over OPC UA (feature `opcua`): `facetwin run FACE --opcua [URL]` serves the
//! twin on the OPC UA Mining companion specifications, so that a mining automation system, an
//! HMI or an outside face-alignment algorithm can be tested against it in the loop.
//!
//! Where it sits: the server is an observer of the face run ([`crate::face::FaceObserver`]).
//! After each physics step it publishes a [`FaceSnapshot`] when the next publication is due
//! (`--opcua-rate-hz`, default 10 Hz of simulated time); the server runs on its own tokio
//! runtime and threads and copies each snapshot into its address space, so the simulation
//! never waits on a client. What a client writes into the alignment inputs comes back through
//! the observer's input port ([`crate::face::FaceInput`]) at the next step.
//!
//! The address space (`docs/opcua.md` has the node map):
//! * the Mining types, imported at run time from the official NodeSet2 files (vendored under
//!   `assets/opcua/`, embedded in the binary): DI, Machinery, Mining General (40560),
//!   RoofSupportSystem (40565-2), FaceAlignmentSystem (40567-2), ShearerLoader (40561-2);
//! * `Objects/Face`: `SimulatedTime` [s]; a `RoofSupportSystemType` instance with the face's
//!   shields (a facetwin object per shield: phase, leg pressures, ram stroke, ram command,
//!   tracking error, offsets from the face line); a `FaceAlignmentSystemType` instance whose
//!   `CurrentSequenceNumber` and `Offsets` are the only writable nodes; a `ShearerLoaderType`
//!   instance with the simulated shearer's `Position` and `DrivingDirection`.
//!
//! Security ([`settings`]): loopback with security policy None by default; anywhere else, or
//! with `--opcua-secure`, Basic256Sha256 with SignAndEncrypt only, with a certificate the
//! server makes on its first start and user names and passwords from `--opcua-users FILE`.

mod address_space;
mod error;
mod offsets;
mod server;
pub mod settings;
mod snapshot;
pub mod users;

pub use error::OpcUaError;
pub use offsets::LongwallShieldOffset;
pub use server::OpcUaServer;
pub use settings::OpcUaSettings;
pub use snapshot::{FaceSnapshot, ShieldSnapshot};
