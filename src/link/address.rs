//! The vehicle's MAVLink address (`udpout:127.0.0.1:14550`…), parsed once.
//!
//! A [`LinkAddress`] is checked when it is made ([`FromStr`]), so the command
//! line rejects a bad `--connect URL` or `plan --upload URL` before any work
//! starts (it is a clap `value_parser`), and every link function takes an
//! address that is known to be of a supported form.

use std::fmt;
use std::str::FromStr;

/// How the link reaches the vehicle: the `mavlink` crate's address schemes
/// that this program supports (no serial port: not built in).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Transport {
    /// `udpin:HOST:PORT`: we bind, the vehicle sends to us.
    UdpIn,
    /// `udpout:HOST:PORT`: we send to the vehicle.
    UdpOut,
    /// `udpbcast:HOST:PORT`: UDP broadcast.
    UdpBroadcast,
    /// `tcpin:HOST:PORT`: we listen for the vehicle's TCP connection.
    TcpIn,
    /// `tcpout:HOST:PORT`: we connect to the vehicle over TCP.
    TcpOut,
}

impl Transport {
    /// The URL scheme (`udpin`, `udpout`, `udpbcast`, `tcpin`, `tcpout`).
    pub fn scheme(self) -> &'static str {
        match self {
            Self::UdpIn => "udpin",
            Self::UdpOut => "udpout",
            Self::UdpBroadcast => "udpbcast",
            Self::TcpIn => "tcpin",
            Self::TcpOut => "tcpout",
        }
    }

    /// Whether we listen (port 0, "any free port", is then allowed).
    pub fn listens(self) -> bool {
        matches!(self, Self::UdpIn | Self::TcpIn)
    }

    fn from_scheme(scheme: &str) -> Option<Self> {
        Some(match scheme {
            "udpin" => Self::UdpIn,
            "udpout" => Self::UdpOut,
            "udpbcast" => Self::UdpBroadcast,
            "tcpin" => Self::TcpIn,
            "tcpout" => Self::TcpOut,
            _ => return None,
        })
    }
}

/// A URL that is not a supported link address (exit 2).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "bad link URL {url:?}: {reason} (expected e.g. udpin:0.0.0.0:14550, \
     udpout:127.0.0.1:14550 or tcpout:127.0.0.1:5760)"
)]
pub struct AddressError {
    /// The URL as given.
    pub url: String,
    /// What is wrong with it.
    pub reason: String,
}

/// A checked MAVLink link address: `scheme:host:port` with a supported
/// [`Transport`], a non-empty host and a port (0 only when we listen).
/// `Display` gives the URL exactly as it was written.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct LinkAddress {
    url: String,
    transport: Transport,
    host: String,
    port: u16,
}

impl LinkAddress {
    /// The URL as written (what the `mavlink` crate opens).
    pub fn as_str(&self) -> &str {
        &self.url
    }

    /// The transport (scheme).
    pub fn transport(&self) -> Transport {
        self.transport
    }

    /// The host part (a name or an IP address).
    pub fn host(&self) -> &str {
        &self.host
    }

    /// The port.
    pub fn port(&self) -> u16 {
        self.port
    }
}

impl FromStr for LinkAddress {
    type Err = AddressError;

    /// Parses `scheme:host:port`; the errors name the URL and the reason.
    fn from_str(url: &str) -> Result<Self, AddressError> {
        let bad = |reason: &str| AddressError {
            url: url.to_string(),
            reason: reason.to_string(),
        };
        let (scheme, addr) = url.split_once(':').ok_or_else(|| bad("missing scheme"))?;
        let transport = match Transport::from_scheme(scheme) {
            Some(t) => t,
            None if scheme == "serial" => {
                return Err(bad("serial links are not built into this program"))
            }
            None => return Err(bad(&format!("unsupported scheme {scheme:?}"))),
        };
        let (host, port) = addr.rsplit_once(':').ok_or_else(|| bad("missing :port"))?;
        if host.is_empty() {
            return Err(bad("missing host"));
        }
        let port = match port.parse::<u16>() {
            Ok(0) if !transport.listens() => return Err(bad("port 0")),
            Ok(p) => p,
            Err(_) => return Err(bad(&format!("bad port {port:?}"))),
        };
        Ok(Self {
            url: url.to_string(),
            transport,
            host: host.to_string(),
            port,
        })
    }
}

impl fmt::Display for LinkAddress {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.url)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn good_addresses_parse() {
        for ok in [
            "udpin:0.0.0.0:14550",
            "udpout:127.0.0.1:14550",
            "tcpout:localhost:5760",
            "udpin:127.0.0.1:0",
            "tcpin:0.0.0.0:5760",
            "udpbcast:192.168.1.255:14550",
        ] {
            let a: LinkAddress = ok.parse().unwrap_or_else(|e| panic!("{ok}: {e}"));
            assert_eq!(a.to_string(), ok);
            assert_eq!(a.as_str(), ok);
        }
        let a: LinkAddress = "tcpout:localhost:5760".parse().unwrap();
        assert_eq!(
            (a.transport(), a.host(), a.port()),
            (Transport::TcpOut, "localhost", 5760)
        );
        assert_eq!(a.transport().scheme(), "tcpout");
        // IPv6 with brackets: the port is after the last colon.
        let a: LinkAddress = "udpout:[::1]:14550".parse().unwrap();
        assert_eq!((a.host(), a.port()), ("[::1]", 14550));
    }

    #[test]
    fn bad_addresses_name_url_and_reason() {
        for (bad, reason) in [
            ("", "missing scheme"),
            ("127.0.0.1:14550", "unsupported scheme \"127.0.0.1\""),
            ("udp:1.2.3.4:5", "unsupported scheme \"udp\""),
            ("udpout:1.2.3.4", "missing :port"),
            ("udpout::5", "missing host"),
            ("udpout:1.2.3.4:x", "bad port \"x\""),
            ("udpout:1.2.3.4:70000", "bad port \"70000\""),
            (
                "serial:/dev/ttyUSB0:57600",
                "serial links are not built into this program",
            ),
            ("file:/tmp/x", "unsupported scheme \"file\""),
            ("udpout:1.2.3.4:0", "port 0"),
            ("bogus://x", "unsupported scheme \"bogus\""),
        ] {
            let e = bad.parse::<LinkAddress>().unwrap_err();
            assert_eq!(e.url, bad);
            assert_eq!(e.reason, reason, "{bad}");
            assert!(e.to_string().contains(bad), "{e}");
        }
        let e = "udp:1.2.3.4:5".parse::<LinkAddress>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "bad link URL \"udp:1.2.3.4:5\": unsupported scheme \"udp\" (expected e.g. \
             udpin:0.0.0.0:14550, udpout:127.0.0.1:14550 or tcpout:127.0.0.1:5760)"
        );
    }
}
