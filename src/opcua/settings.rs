//! How the OPC UA server is reached and secured (`--opcua`, `--opcua-rate-hz`,
//! `--opcua-secure`, `--opcua-users`, `--opcua-pki`).
//!
//! * An endpoint on a loopback address (127.0.0.0/8, `[::1]`, `localhost`) is served with
//!   security policy None and anonymous users, unless `--opcua-secure` is given.
//! * An endpoint on any other address, or `--opcua-secure`, is served with Basic256Sha256
//!   with SignAndEncrypt only, user names and passwords from `--opcua-users FILE`
//!   (format in [`crate::opcua::users`]), no anonymous users. The server's certificate and
//!   private key are made on its first start under the PKI folder (`--opcua-pki`, default
//!   `$XDG_DATA_HOME/facetwin/opcua-pki`, else `~/.local/share/facetwin/opcua-pki`):
//!   `own/cert.der`, `private/private.pem`; a client's certificate is trusted once it is in
//!   `trusted/` (a refused one is put in `rejected/`).

use super::error::OpcUaError;
use std::net::IpAddr;
use std::path::PathBuf;

/// The default endpoint: loopback, the OPC UA port.
pub const DEFAULT_ENDPOINT: &str = "opc.tcp://127.0.0.1:4840";
/// The default publication rate [Hz of simulated time].
pub const DEFAULT_RATE_HZ: f64 = 10.0;

/// Everything the server needs besides the face.
#[derive(Debug, Clone, PartialEq)]
pub struct OpcUaSettings {
    /// The endpoint URL as given.
    pub url: String,
    /// Host to bind (a name or an address).
    pub host: String,
    /// TCP port.
    pub port: u16,
    /// The endpoint's path ("/" when none).
    pub path: String,
    /// Snapshots per second of simulated time.
    pub rate_hz: f64,
    /// `--opcua-secure`: security even on loopback.
    pub secure: bool,
    /// `--opcua-users FILE`.
    pub users_file: Option<PathBuf>,
    /// Where the server's certificate and the trusted clients' live.
    pub pki_dir: PathBuf,
}

impl OpcUaSettings {
    /// Settings for `url` (`opc.tcp://HOST:PORT[/PATH]`), the rest at their defaults.
    pub fn new(url: &str) -> Result<Self, OpcUaError> {
        let bad = |why: &str| OpcUaError::Endpoint {
            url: url.to_string(),
            why: why.to_string(),
        };
        let rest = url
            .strip_prefix("opc.tcp://")
            .ok_or_else(|| bad("the URL must start with opc.tcp://"))?;
        let (authority, path) = match rest.find('/') {
            Some(i) => (&rest[..i], &rest[i..]),
            None => (rest, "/"),
        };
        let (host, port) = if let Some(v6) = authority.strip_prefix('[') {
            let (h, p) = v6
                .split_once(']')
                .ok_or_else(|| bad("an IPv6 address needs its closing ]"))?;
            (h, p.strip_prefix(':').unwrap_or(""))
        } else {
            authority.rsplit_once(':').unwrap_or((authority, ""))
        };
        if host.is_empty() {
            return Err(bad("no host"));
        }
        let port = if port.is_empty() {
            4840
        } else {
            port.parse::<u16>()
                .map_err(|_| bad("the port must be a number from 1 to 65535"))?
        };
        if port == 0 {
            return Err(bad("the port must be a number from 1 to 65535"));
        }
        Ok(Self {
            url: url.to_string(),
            host: host.to_string(),
            port,
            path: path.to_string(),
            rate_hz: DEFAULT_RATE_HZ,
            secure: false,
            users_file: None,
            pki_dir: default_pki_dir(),
        })
    }

    /// Whether the endpoint's host is a loopback address or `localhost`.
    pub fn is_loopback(&self) -> bool {
        self.host.eq_ignore_ascii_case("localhost")
            || self.host.parse::<IpAddr>().is_ok_and(|a| a.is_loopback())
    }

    /// Whether the server requires Basic256Sha256 and user names: asked for, or bound
    /// anywhere but loopback.
    pub fn requires_security(&self) -> bool {
        self.secure || !self.is_loopback()
    }
}

/// `$XDG_DATA_HOME/facetwin/opcua-pki`, else `$HOME/.local/share/facetwin/opcua-pki`, else
/// `opcua-pki` in the working folder.
pub fn default_pki_dir() -> PathBuf {
    let base = std::env::var_os("XDG_DATA_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/share")));
    match base {
        Some(b) => b.join("facetwin").join("opcua-pki"),
        None => PathBuf::from("opcua-pki"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_parse_and_only_loopback_goes_without_security() {
        let s = OpcUaSettings::new("opc.tcp://127.0.0.1:4841").expect("loopback");
        assert_eq!(
            (s.host.as_str(), s.port, s.path.as_str()),
            ("127.0.0.1", 4841, "/")
        );
        assert!(s.is_loopback() && !s.requires_security());
        let s = OpcUaSettings::new("opc.tcp://[::1]:4842/face").expect("v6");
        assert_eq!(
            (s.host.as_str(), s.port, s.path.as_str()),
            ("::1", 4842, "/face")
        );
        assert!(!s.requires_security());
        let s = OpcUaSettings::new("opc.tcp://0.0.0.0:4840").expect("any");
        assert!(s.requires_security());
        let s = OpcUaSettings::new("opc.tcp://localhost").expect("default port");
        assert_eq!(s.port, 4840);
        for bad in [
            "http://127.0.0.1:4840",
            "opc.tcp://:4840",
            "opc.tcp://h:x",
            "opc.tcp://h:0",
        ] {
            assert!(OpcUaSettings::new(bad).is_err(), "{bad}");
        }
    }
}
