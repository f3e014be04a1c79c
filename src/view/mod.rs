//! `cylstereo view`: a local web viewer of a `stereo` output folder.
//!
//! [`server`] is a small HTTP/1.1 server on std's `TcpListener` (GET and HEAD, one thread per
//! connection, `Connection: close`): the viewer is a handful of static files and a folder
//! listing, for one user on one machine or headset, so no async runtime or HTTP crate is needed.
//! It serves:
//!
//! - `/` and the page's files ([`assets`]): `web/` of the repository (the page and three.js
//!   0.187.0, vendored), embedded in the binary, so an installed binary needs no files beside it;
//! - `/api/outputs`: the output folder's files as JSON, from which the page picks what to show;
//! - `/out/PATH`: a file under the output folder, resolved by [`resolve`], which refuses
//!   `..`, absolute paths and symlinks leading out of the folder.
//!
//! Nothing is fetched from the internet: the page imports only the embedded three.js.

pub mod assets;
pub mod resolve;
pub mod server;

pub use server::{ViewServer, is_loopback_host};

use std::path::PathBuf;

/// Why the viewer could not start or serve.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// The output folder is missing or not a folder.
    #[error("{}: not a folder (run `cylstereo stereo PHOTO -o {}` first)", path.display(), path.display())]
    NotAFolder {
        /// The folder given.
        path: PathBuf,
    },
    /// The address could not be bound (in use, or not this machine's).
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        /// `host:port`.
        addr: String,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// Another I/O failure of the listener or the folder.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
}
