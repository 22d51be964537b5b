//! The `LMDscandata` telegram (answer to `sRN LMDscandata`, or the `sSN LMDscandata` event
//! stream once `sEN LMDscandata 1` is sent), field by field as in the LMS1xx / TiM telegram
//! listing, and its conversion to a [`LaserScan`].

use super::fields::{FieldReader, FieldWriter};
use super::models::LaserModel;
use super::SickError;
use crate::types::{LaserScan, Pose2};

/// Angles in the telegram are in 1/10000 degree.
const ANGLE_UNITS_PER_DEG: f64 = 10_000.0;
/// Smallest scale factor accepted (scanners send 1 or 2 mm per unit). A tiny one, such as
/// the subnormal CoLa A `00000001`, made every range 0 m once in f32.
const MIN_SCALE: f32 = 1e-6;
/// Most beams a scan may have; above every SICK scanner, bounds work on garbage.
pub const MAX_BEAMS: usize = 10_000;

/// One output channel (`DIST1`, `RSSI1`, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    pub content: String,
    pub scale: f32,
    pub offset: f32,
    /// Angle of the first value, 1/10000 degree, scanner frame (90° straight ahead).
    pub start_angle: i32,
    /// Angle between values, 1/10000 degree.
    pub angular_step: u16,
    pub values: Vec<u16>,
}

/// A scan telegram, every field up to the 8-bit channels (position, name, comment, time and
/// event blocks that may follow are not used and not read).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ScanTelegram {
    pub version: u16,
    pub device_number: u16,
    pub serial_number: u32,
    /// Device status (two bytes; 0 = OK, see [`ScanTelegram::status_problem`]).
    pub device_status: u16,
    pub telegram_counter: u16,
    pub scan_counter: u16,
    pub time_since_start_us: u32,
    pub time_of_transmission_us: u32,
    pub digital_inputs: u16,
    pub digital_outputs: u16,
    pub layer_angle: u16,
    /// Scan frequency, 1/100 Hz (2500 = 25 Hz).
    pub scan_frequency: u32,
    /// Measurement frequency, 100 Hz units.
    pub measurement_frequency: u32,
    /// Encoder (position, speed) pairs.
    pub encoders: Vec<(u32, u16)>,
    pub channels16: Vec<Channel>,
    pub channels8: Vec<Channel>,
}

/// Most encoders or channels of one kind a telegram may list; above every SICK scanner
/// (LMS1xx: 5 distance, 5 RSSI channels).
pub const MAX_BLOCKS: u32 = 8;

/// A block count. One over [`MAX_BLOCKS`] is an error: reading only the first few would read
/// the rest of the telegram as the wrong fields.
fn count(r: &mut dyn FieldReader, what: &'static str) -> Result<u32, SickError> {
    let count = r.uint(2, what)?;
    if count > MAX_BLOCKS {
        return Err(SickError::TooMany {
            what,
            count,
            max: MAX_BLOCKS,
        });
    }
    Ok(count)
}

fn read_channel(r: &mut dyn FieldReader, bits8: bool) -> Result<Channel, SickError> {
    let content = r.name(5, "channel content")?;
    let scale = r.real("scale factor")?;
    let offset = r.real("scale offset")?;
    let start_angle = r.int32("start angle")?;
    let angular_step = r.uint(2, "angular step")? as u16;
    let count = r.uint(2, "number of data")?;
    if count > MAX_BEAMS as u32 {
        return Err(SickError::TooMany {
            what: "number of data",
            count,
            max: MAX_BEAMS as u32,
        });
    }
    let count = count as usize;
    let width = if bits8 { 1 } else { 2 };
    let values = (0..count)
        .map(|_| r.uint(width, "data value").map(|v| v as u16))
        .collect::<Result<_, _>>()?;
    Ok(Channel {
        content,
        scale,
        offset,
        start_angle,
        angular_step,
        values,
    })
}

fn write_channel(w: &mut dyn FieldWriter, c: &Channel, bits8: bool) {
    w.name(&c.content);
    w.real(c.scale);
    w.real(c.offset);
    w.int32(c.start_angle);
    w.uint(u32::from(c.angular_step), 2);
    w.uint(c.values.len() as u32, 2);
    for v in &c.values {
        w.uint(u32::from(*v), if bits8 { 1 } else { 2 });
    }
}

impl ScanTelegram {
    /// Reads the fields after `sSN LMDscandata` / `sRA LMDscandata`.
    pub fn read(r: &mut dyn FieldReader) -> Result<Self, SickError> {
        let two_bytes = |r: &mut dyn FieldReader, what| -> Result<u16, SickError> {
            Ok(((r.uint(1, what)? << 8) | r.uint(1, what)?) as u16)
        };
        let mut t = Self {
            version: r.uint(2, "version")? as u16,
            device_number: r.uint(2, "device number")? as u16,
            serial_number: r.uint(4, "serial number")?,
            device_status: two_bytes(r, "device status")?,
            telegram_counter: r.uint(2, "telegram counter")? as u16,
            scan_counter: r.uint(2, "scan counter")? as u16,
            time_since_start_us: r.uint(4, "time since start")?,
            time_of_transmission_us: r.uint(4, "time of transmission")?,
            digital_inputs: two_bytes(r, "digital inputs")?,
            digital_outputs: two_bytes(r, "digital outputs")?,
            layer_angle: r.uint(2, "layer angle")? as u16,
            scan_frequency: r.uint(4, "scan frequency")?,
            measurement_frequency: r.uint(4, "measurement frequency")?,
            ..Self::default()
        };
        let encoders = count(r, "number of encoders")?;
        for _ in 0..encoders {
            let position = r.uint(4, "encoder position")?;
            let speed = r.uint(2, "encoder speed")? as u16;
            t.encoders.push((position, speed));
        }
        let n16 = count(r, "number of 16-bit channels")?;
        for _ in 0..n16 {
            t.channels16.push(read_channel(r, false)?);
        }
        // Older firmware may end the telegram here.
        if !r.at_end() {
            let n8 = count(r, "number of 8-bit channels")?;
            for _ in 0..n8 {
                t.channels8.push(read_channel(r, true)?);
            }
        }
        Ok(t)
    }

    pub fn write(&self, w: &mut dyn FieldWriter) {
        w.uint(u32::from(self.version), 2);
        w.uint(u32::from(self.device_number), 2);
        w.uint(self.serial_number, 4);
        w.uint(u32::from(self.device_status >> 8), 1);
        w.uint(u32::from(self.device_status & 0xFF), 1);
        w.uint(u32::from(self.telegram_counter), 2);
        w.uint(u32::from(self.scan_counter), 2);
        w.uint(self.time_since_start_us, 4);
        w.uint(self.time_of_transmission_us, 4);
        for v in [self.digital_inputs, self.digital_outputs] {
            w.uint(u32::from(v >> 8), 1);
            w.uint(u32::from(v & 0xFF), 1);
        }
        w.uint(u32::from(self.layer_angle), 2);
        w.uint(self.scan_frequency, 4);
        w.uint(self.measurement_frequency, 4);
        w.uint(self.encoders.len() as u32, 2);
        for (p, s) in &self.encoders {
            w.uint(*p, 4);
            w.uint(u32::from(*s), 2);
        }
        w.uint(self.channels16.len() as u32, 2);
        for c in &self.channels16 {
            write_channel(w, c, false);
        }
        w.uint(self.channels8.len() as u32, 2);
        for c in &self.channels8 {
            write_channel(w, c, true);
        }
        // Position, name, comment, time and event blocks: none.
        for _ in 0..5 {
            w.uint(0, 2);
        }
    }

    /// A device status that reports a fault: `Some((usable, meaning))`. 0 is OK and 1 an
    /// error (the scan is dropped); no source found gives other values a meaning (the
    /// pollution warnings once read into 2 and 4 are in none), so they are reported as
    /// "status n" and the scan is used, as sick_scan_xd does (it never reads the field; a
    /// recorded LMS111 sends 0x0100 with good scans, see the fixture in `tests.rs`).
    pub fn status_problem(&self) -> Option<(bool, String)> {
        match self.device_status {
            0 => None,
            1 => Some((false, "device error".into())),
            n => Some((true, format!("device status {n:#06x} (meaning unknown)"))),
        }
    }

    /// The distance channel as a scan (stamp and odometry pose left for the driver to fill).
    /// Any inconsistency rejects the scan: no bad data reaches the engine.
    pub fn to_scan(
        &self,
        model: LaserModel,
        laser_in_robot: Pose2,
        expected_beams: Option<usize>,
    ) -> Result<LaserScan, SickError> {
        if let Some((false, meaning)) = self.status_problem() {
            return Err(SickError::DeviceStatus {
                status: self.device_status,
                meaning,
            });
        }
        let c = self
            .channels16
            .iter()
            .find(|c| c.content == "DIST1")
            .ok_or_else(|| SickError::BadScan("no DIST1 channel".into()))?;
        let bad = |why: String| Err(SickError::BadScan(why));
        let n = c.values.len();
        if n < 2 {
            return bad(format!("DIST1 has {n} values"));
        }
        if let Some(expected) = expected_beams.filter(|&e| e != n) {
            return bad(format!("DIST1 has {n} values, expected {expected}"));
        }
        if !(c.scale.is_finite() && c.scale >= MIN_SCALE && c.offset.is_finite()) {
            return bad(format!("scale {} offset {}", c.scale, c.offset));
        }
        let step_deg = f64::from(c.angular_step) / ANGLE_UNITS_PER_DEG;
        if c.angular_step == 0 || step_deg * (n - 1) as f64 > 360.0 {
            return bad(format!("angular step {step_deg}° over {n} values"));
        }
        let units = model.units();
        let start_deg = f64::from(c.start_angle) / ANGLE_UNITS_PER_DEG - units.forward_deg;
        let ranges_m: Vec<f32> = c
            .values
            .iter()
            .map(|&v| {
                // sick_scan_xd (sick_lmd_scandata_parser.cpp, parseCommonBinaryResultTelegram,
                // `process_dist`): range = value * scale * 0.001 + offset, the offset in
                // metres.
                let m = f64::from(v) * f64::from(c.scale) / 1000.0 + f64::from(c.offset);
                // 0 is the scanner's "no measurement" (no echo, dazzled, or too close):
                // sick_scan_xd publishes it as 0 m, below range_min, which ROS reads as
                // invalid. Unknown: it never clears cells.
                if v == 0 || m <= 0.0 {
                    f32::NAN
                } else {
                    m as f32
                }
            })
            .collect();
        Ok(LaserScan {
            stamp_s: 0.0,
            pose_in_odom: Pose2::default(),
            laser_in_robot,
            angle_min_rad: start_deg.to_radians(),
            angle_increment_rad: step_deg.to_radians(),
            range_min_m: units.range_min_m,
            range_max_m: units.range_max_m,
            ranges_m,
        })
    }
}
