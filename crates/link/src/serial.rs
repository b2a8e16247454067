//! Serial ports (through `serialport`, built without libudev: no port enumeration).
//!
//! A port is opened raw (8N1, no flow control) with a short read timeout, so that the
//! [`Client`](crate::client::Client) can keep its own deadlines.

use std::time::Duration;

use serialport::SerialPort;

/// The default baud rate (the paper's RF serial modules run at 9600 baud).
pub const DEFAULT_BAUD: u32 = 9600;

/// How long one read waits for a byte before giving the caller its turn.
pub const READ_SLICE: Duration = Duration::from_millis(5);

/// Open a serial port (a device such as `/dev/ttyUSB0`, or a pseudo-terminal).
pub fn open(path: &str, baud: u32) -> Result<Box<dyn SerialPort>, serialport::Error> {
    serialport::new(path, baud)
        .data_bits(serialport::DataBits::Eight)
        .parity(serialport::Parity::None)
        .stop_bits(serialport::StopBits::One)
        .flow_control(serialport::FlowControl::None)
        .timeout(READ_SLICE)
        .open()
}

/// A pseudo-terminal pair: the robot's end (the master) and the path a host opens.
///
/// The slave end is kept open here as well, so the robot's end stays usable while hosts
/// come and go (a pty master reads an error while no slave is open).
#[cfg(unix)]
pub struct Pty {
    /// The robot's end.
    pub master: serialport::TTYPort,
    _slave: serialport::TTYPort,
    /// The path of the host's end, such as `/dev/pts/3`.
    pub path: String,
}

#[cfg(unix)]
impl Pty {
    /// Open a new pseudo-terminal pair, in raw mode.
    pub fn open() -> Result<Self, serialport::Error> {
        let (mut master, slave) = serialport::TTYPort::pair()?;
        let path = slave.name().ok_or_else(|| {
            serialport::Error::new(serialport::ErrorKind::NoDevice, "pty has no slave name")
        })?;
        master.set_timeout(READ_SLICE)?;
        Ok(Self {
            master,
            _slave: slave,
            path,
        })
    }
}
