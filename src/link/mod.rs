//! The MAVLink link to a vehicle: mission transfer over UDP/TCP, commands,
//! telemetry.
//!
//! Two layers, in the style of MAVSDK's mission transfer:
//! - [`transfer`]: the mission protocol as state machines that do no I/O
//!   (messages and clock ticks in, messages and an outcome out), with the item
//!   codec in [`codec`];
//! - a thin tokio driver: [`Link::connect`] opens the [`LinkAddress`], sends
//!   our GCS heartbeat at 1 Hz and waits for the vehicle's; the transfer
//!   functions ([`upload_mission`], [`download_mission`], [`clear_mission`],
//!   [`upload_and_verify`]) run a machine, `select!`ing between the messages
//!   the reception task forwards and the machine's next deadline (its
//!   adaptive resend timeout; at most 50 ms apart).
//!
//! Files, upstream first: [`address`] (the parsed URL), [`operation`],
//! [`codec`], [`transfer`], [`stats`], [`telemetry`] (the vehicle's
//! heartbeats and the subscription to its other messages), `receive.rs` (the
//! reception task, signing checks), `hints.rs` (the likely cause of a
//! failure), [`connection`] (socket, signing, our heartbeat), [`error`],
//! [`driver`] (runs a machine), [`verify`], [`command`] (`COMMAND_LONG`).
//!
//! Progress is reported through a callback `(Progress)`, so the binary can draw
//! a bar without the library knowing about terminals.

pub mod address;
pub mod codec;
pub mod command;
pub mod connection;
pub mod driver;
pub mod error;
mod hints;
pub mod operation;
mod receive;
pub mod stats;
pub mod telemetry;
pub mod transfer;
pub mod verify;

pub use address::{AddressError, LinkAddress, Transport};
pub use connection::{Link, LinkConfig};
pub use driver::{
    clear_mission, download_mission, download_mission_with_progress, upload_mission,
    upload_mission_with_progress, DownloadReport, UploadReport, TICK,
};
pub use error::LinkError;
pub use operation::{Operation, Progress, ProgressEvent};
pub use stats::LinkStats;
pub use telemetry::{flavor_of, Messages, VehicleInfo};
pub use transfer::{
    Clear, Download, RawItem, Restart, Transfer, TransferConfig, TransferError, TransferStats,
    Upload, Waiting,
};
pub use verify::{
    compare_missions, first_difference, upload_and_verify, upload_and_verify_with_progress,
    VerifyReport,
};
