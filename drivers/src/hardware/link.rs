//! A byte stream to one device: TCP (`host:port`, e.g. a serial-to-Ethernet bridge or a SICK
//! scanner's own port) or a serial port (tty path and baud rate, 8N1, no flow control). Both
//! read with a timeout, so every codec runs over either unchanged. UDP (one message per
//! datagram) carries VISCA over IP.

use std::io::{ErrorKind, Read, Write};
use std::net::{TcpStream, ToSocketAddrs, UdpSocket};
use std::time::Duration;

use serde::{Deserialize, Serialize};

/// Where a device is wired.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum LinkConfig {
    /// TCP to `address` (`host:port`).
    Tcp { address: String },
    /// A serial port: `path` (e.g. `/dev/ttyUSB0`) at `baud` bits per second.
    Serial { path: String, baud: u32 },
    /// UDP datagrams to `address` (`host:port`): one message per datagram (VISCA over IP).
    Udp { address: String },
}

impl std::fmt::Display for LinkConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Tcp { address } => write!(f, "{address}"),
            Self::Serial { path, baud } => write!(f, "{path}@{baud}"),
            Self::Udp { address } => write!(f, "udp://{address}"),
        }
    }
}

/// A link fault, naming the address.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    #[error("{address}: cannot open: {message}")]
    Open { address: String, message: String },
    #[error("{address}: connection closed by the device")]
    Closed { address: String },
    #[error("{address}: {source}")]
    Io {
        address: String,
        source: std::io::Error,
    },
}

enum Stream {
    Tcp(TcpStream),
    Serial(Box<dyn serialport::SerialPort>),
    Udp(UdpSocket),
}

/// An open link.
pub struct Link {
    address: String,
    stream: Stream,
}

impl std::fmt::Debug for Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Link")
            .field("address", &self.address)
            .finish()
    }
}

impl Link {
    /// Opens `config`; connecting waits at most `connect_timeout`, each read `read_timeout`.
    pub fn open(
        config: &LinkConfig,
        connect_timeout: Duration,
        read_timeout: Duration,
    ) -> Result<Self, LinkError> {
        let address = config.to_string();
        let open_err = |message: String| LinkError::Open {
            address: address.clone(),
            message,
        };
        let stream = match config {
            LinkConfig::Tcp { address: host_port } => {
                let addrs: Vec<_> = host_port
                    .to_socket_addrs()
                    .map_err(|e| open_err(format!("bad address: {e}")))?
                    .collect();
                let mut last = open_err("address resolves to nothing".into());
                let mut found = None;
                for a in addrs {
                    match TcpStream::connect_timeout(&a, connect_timeout) {
                        Ok(s) => {
                            found = Some(s);
                            break;
                        }
                        Err(e) => last = open_err(e.to_string()),
                    }
                }
                let s = found.ok_or(last)?;
                // Commands are small and latency matters more than throughput.
                let _ = s.set_nodelay(true);
                s.set_read_timeout(Some(read_timeout))
                    .and_then(|()| s.set_write_timeout(Some(connect_timeout)))
                    .map_err(|e| open_err(e.to_string()))?;
                Stream::Tcp(s)
            }
            LinkConfig::Serial { path, baud } => {
                let port = serialport::new(path.as_str(), *baud)
                    .timeout(read_timeout)
                    .open()
                    .map_err(|e| open_err(e.to_string()))?;
                Stream::Serial(port)
            }
            LinkConfig::Udp { address: host_port } => {
                let s = UdpSocket::bind("0.0.0.0:0")
                    .and_then(|s| s.connect(host_port.as_str()).map(|()| s))
                    .and_then(|s| s.set_read_timeout(Some(read_timeout)).map(|()| s))
                    .map_err(|e| open_err(e.to_string()))?;
                Stream::Udp(s)
            }
        };
        Ok(Self { address, stream })
    }

    /// Whether each read and write is one whole datagram (UDP) rather than a byte stream.
    pub fn is_datagram(&self) -> bool {
        matches!(self.stream, Stream::Udp(_))
    }

    pub fn address(&self) -> &str {
        &self.address
    }

    /// Reads what has arrived, waiting at most the read timeout; `Ok(0)`: nothing came.
    pub fn read(&mut self, buf: &mut [u8]) -> Result<usize, LinkError> {
        let result = match &mut self.stream {
            Stream::Tcp(s) => match s.read(buf) {
                // A TCP read of 0 bytes is the peer closing; a serial port has no such thing.
                Ok(0) if !buf.is_empty() => {
                    return Err(LinkError::Closed {
                        address: self.address.clone(),
                    })
                }
                r => r,
            },
            Stream::Serial(p) => p.read(buf),
            Stream::Udp(s) => s.recv(buf),
        };
        match result {
            Ok(n) => Ok(n),
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                ) =>
            {
                Ok(0)
            }
            Err(source) => Err(LinkError::Io {
                address: self.address.clone(),
                source,
            }),
        }
    }

    pub fn write_all(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        let result = match &mut self.stream {
            Stream::Tcp(s) => s.write_all(bytes).and_then(|()| s.flush()),
            Stream::Serial(p) => p.write_all(bytes).and_then(|()| p.flush()),
            Stream::Udp(s) => s.send(bytes).map(|_| ()),
        };
        result.map_err(|source| LinkError::Io {
            address: self.address.clone(),
            source,
        })
    }
}
