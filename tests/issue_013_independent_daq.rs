//! Against a DAQ written here from the Modbus spec, `facetwin rig` without `--arm` never sends
//! a write request (not during the run, not at its end, not after a fault) and records every
//! control period up to its end or its fault; armed, a stopped scan counter puts both valves
//! at 0 V and the enable coil off within `stale_cycles + 1` loop cycles of the counter's last
//! advance; an e-stop pressed while armed (the bit set, or a reply without bits) writes the
//! safe state in the same cycle, and one pressed before arming refuses to arm, writing
//! nothing.
//!
//! The DAQ is independent of the code under test: a Modbus TCP server on `std::net` written
//! from the Modbus Application Protocol Specification V1.1b3 and the Modbus Messaging on
//! TCP/IP Implementation Guide V1.0b (MBAP header: transaction id, protocol 0, length, unit
//! id; function codes 0x01–0x06, 0x0F, 0x10; exceptions 0x01 illegal function, 0x02 illegal
//! data address, 0x03 illegal data value), not the project's emulator nor tokio-modbus's
//! server. It serves the layout of `assets/rig/paper-rig.toml` (checked against the file) and
//! simulates the least a frozen-sensor check needs to tell a live sensor: while the enable
//! coil is on, each rod moves with its valve command (an ideal flow-controlled valve: full
//! scale moves it `COUNTS_PER_CONVERSION_AT_FULL_SCALE` counts per conversion); positions and
//! pressures are otherwise what the test sets, plus a one-count dither that changes with every
//! conversion (4.6 µm, as an ADC's noise would). Its scan counter advances once per read of
//! the input block and can be told to stop after N reads.
//! It logs every request in the order it arrives.
//!
//! Cycles are counted in the log (one loop cycle = one read of the input block), never in
//! wall time. The map is the shipped one with `read_timeout_s` raised from 10 ms to 0.5 s: on
//! a shared CI machine a scheduling stall is not the fault under test (assets/rig/README.md
//! says to raise it there); every other value, `stale_cycles` included, is the shipped one.
//! Every thread ends by itself (end of connection, or the DAQ dropped); the time limits are
//! hang guards only.

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::PathBuf;
use std::process::{Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

// ---------------------------------------------------------------------------------------------
// The DAQ
// ---------------------------------------------------------------------------------------------

// Function codes (Modbus Application Protocol V1.1b3, §6).
const READ_COILS: u8 = 0x01;
const READ_DISCRETE_INPUTS: u8 = 0x02;
const READ_HOLDING_REGISTERS: u8 = 0x03;
const READ_INPUT_REGISTERS: u8 = 0x04;
const WRITE_SINGLE_COIL: u8 = 0x05;
const WRITE_SINGLE_REGISTER: u8 = 0x06;
const WRITE_MULTIPLE_COILS: u8 = 0x0F;
const WRITE_MULTIPLE_REGISTERS: u8 = 0x10;
const WRITE_FUNCTIONS: [u8; 4] = [
    WRITE_SINGLE_COIL,
    WRITE_SINGLE_REGISTER,
    WRITE_MULTIPLE_COILS,
    WRITE_MULTIPLE_REGISTERS,
];

// Exception codes (§7).
const ILLEGAL_FUNCTION: u8 = 0x01;
const ILLEGAL_DATA_ADDRESS: u8 = 0x02;
const ILLEGAL_DATA_VALUE: u8 = 0x03;

// The paper-rig layout: input registers 0, 1 positions (u16), 2..=5 pressures (u16: cylinder 1
// cap, rod, cylinder 2 cap, rod), 6 scan counter; holding registers 0, 1 valves (i16); coil 0
// output enable; discrete input 0 e-stop (pressed when true).
const INPUT_REGISTERS: usize = 7;
const SCAN_COUNTER: usize = 6;
const HOLDING_REGISTERS: usize = 2;
const COILS: usize = 1;
const DISCRETE_INPUTS: usize = 1;
const ENABLE_COIL: u16 = 0;

/// One request as the DAQ received it.
#[derive(Debug, Clone, PartialEq)]
struct Logged {
    /// Since the DAQ started (for the reader of a failure; never asserted on).
    at: Duration,
    /// Which connection (0 = the first accepted).
    connection: usize,
    unit_id: u8,
    function: u8,
    address: u16,
    /// Registers or bits asked for or written.
    count: u16,
    /// Written registers, or written bits as 0/1; empty for reads and malformed requests.
    values: Vec<u16>,
}

impl Logged {
    fn is_write(&self) -> bool {
        WRITE_FUNCTIONS.contains(&self.function)
    }

    /// A read of the input block that carries the scan counter: one loop cycle.
    fn is_cycle(&self) -> bool {
        self.function == READ_INPUT_REGISTERS
            && usize::from(self.address) <= SCAN_COUNTER
            && SCAN_COUNTER < usize::from(self.address) + usize::from(self.count)
    }

    /// (address, value) of every holding register this request writes.
    fn registers_written(&self) -> Vec<(u16, u16)> {
        match self.function {
            WRITE_SINGLE_REGISTER | WRITE_MULTIPLE_REGISTERS => self.spread(),
            _ => Vec::new(),
        }
    }

    /// (address, 0/1) of every coil this request writes.
    fn coils_written(&self) -> Vec<(u16, u16)> {
        match self.function {
            WRITE_SINGLE_COIL | WRITE_MULTIPLE_COILS => self.spread(),
            _ => Vec::new(),
        }
    }

    fn spread(&self) -> Vec<(u16, u16)> {
        (self.address..).zip(self.values.iter().copied()).collect()
    }
}

/// What the DAQ serves.
#[derive(Debug, Clone)]
struct DaqSetup {
    /// Position counts (0.3 m / 65535 per count) before the dither.
    position_counts: [u16; 2],
    /// Pressure counts (10 MPa / 65535 per count).
    pressure_counts: [u16; 4],
    /// The scan counter advances on this many reads of the input block, then stops (`None`:
    /// never stops).
    scan_advances: Option<u32>,
    /// The e-stop bit is set from this many reads of the input block on (`Some(0)`: from the
    /// start; `None`: never).
    estop_pressed_from: Option<u32>,
    /// From then on, answer the e-stop read with a byte count of 0 (no bits at all) rather
    /// than with the bit set.
    estop_reply_without_bits: bool,
}

struct Tables {
    setup: DaqSetup,
    holding: [u16; HOLDING_REGISTERS],
    coils: [bool; COILS],
    /// Reads of the input block so far.
    scans: u32,
    /// Each rod's travel from its set position, in counts.
    travel_counts: [f64; 2],
}

/// Rod travel per conversion with a valve at full scale (±32767 counts, ±10 V): 100 counts
/// of 4.6 µm in 5 ms, 92 mm/s.
const COUNTS_PER_CONVERSION_AT_FULL_SCALE: f64 = 100.0;

impl Tables {
    /// The scan counter now: the number of conversions made.
    fn counter(&self) -> u32 {
        self.setup
            .scan_advances
            .map_or(self.scans, |n| self.scans.min(n))
    }

    fn input_registers(&self) -> [u16; INPUT_REGISTERS] {
        let conversion = self.counter();
        let dither = (conversion % 2) as u16;
        let p = self.setup.position_counts;
        let q = self.setup.pressure_counts;
        let at = |i: usize| {
            let y = f64::from(p[i]) + self.travel_counts[i].round() + f64::from(dither);
            y.clamp(0.0, f64::from(u16::MAX)) as u16
        };
        [at(0), at(1), q[0], q[1], q[2], q[3], conversion as u16]
    }
}

fn be16(b: &[u8]) -> u16 {
    u16::from_be_bytes([b[0], b[1]])
}

fn exception(function: u8, code: u8) -> Vec<u8> {
    vec![function | 0x80, code]
}

fn pack_bits(bits: &[bool]) -> Vec<u8> {
    let mut bytes = vec![0u8; bits.len().div_ceil(8)];
    for (i, &b) in bits.iter().enumerate() {
        if b {
            bytes[i / 8] |= 1 << (i % 8);
        }
    }
    bytes
}

/// The start and quantity of a read or of a multiple write, when `pdu` is long enough.
fn address_and_count(pdu: &[u8]) -> Option<(u16, u16)> {
    (pdu.len() >= 5).then(|| (be16(&pdu[1..3]), be16(&pdu[3..5])))
}

/// Checks of §6 in the spec's order: quantity (0x03), then address (0x02).
fn check_span(pdu: &[u8], max_count: u16, table_len: usize) -> Result<(u16, u16), u8> {
    let (address, count) = address_and_count(pdu).ok_or(ILLEGAL_DATA_VALUE)?;
    if count == 0 || count > max_count {
        return Err(ILLEGAL_DATA_VALUE);
    }
    if usize::from(address) + usize::from(count) > table_len {
        return Err(ILLEGAL_DATA_ADDRESS);
    }
    Ok((address, count))
}

/// The reply PDU to `pdu` (function code first), and the values the request wrote.
fn answer(t: &mut Tables, pdu: &[u8]) -> (Vec<u8>, Vec<u16>) {
    let function = pdu[0];
    let result = match function {
        READ_COILS | READ_DISCRETE_INPUTS => read_bits(t, pdu).map(|r| (r, Vec::new())),
        READ_HOLDING_REGISTERS | READ_INPUT_REGISTERS => {
            read_registers(t, pdu).map(|r| (r, Vec::new()))
        }
        WRITE_SINGLE_COIL | WRITE_SINGLE_REGISTER => {
            write_single(t, pdu).map(|v| (pdu.to_vec(), vec![v]))
        }
        WRITE_MULTIPLE_COILS | WRITE_MULTIPLE_REGISTERS => {
            write_multiple(t, pdu).map(|v| (pdu[..5].to_vec(), v))
        }
        _ => Err(ILLEGAL_FUNCTION),
    };
    result.unwrap_or_else(|code| (exception(function, code), Vec::new()))
}

/// 0x01, 0x02: byte count, then the bits packed LSB first.
fn read_bits(t: &Tables, pdu: &[u8]) -> Result<Vec<u8>, u8> {
    let function = pdu[0];
    let pressed = t.setup.estop_pressed_from.is_some_and(|n| t.scans >= n);
    let all = if function == READ_COILS {
        t.coils.to_vec()
    } else {
        vec![pressed && !t.setup.estop_reply_without_bits; DISCRETE_INPUTS]
    };
    let (address, count) = check_span(pdu, 2000, all.len())?;
    if function == READ_DISCRETE_INPUTS && pressed && t.setup.estop_reply_without_bits {
        return Ok(vec![function, 0]);
    }
    let bytes = pack_bits(&all[usize::from(address)..usize::from(address + count)]);
    let mut out = vec![function, bytes.len() as u8];
    out.extend(bytes);
    Ok(out)
}

/// 0x03, 0x04: byte count, then the registers big-endian. A read of the input block that
/// covers the scan counter is a conversion: the counter advances (until told to stop).
fn read_registers(t: &mut Tables, pdu: &[u8]) -> Result<Vec<u8>, u8> {
    let function = pdu[0];
    let table_len = if function == READ_INPUT_REGISTERS {
        INPUT_REGISTERS
    } else {
        HOLDING_REGISTERS
    };
    let (address, count) = check_span(pdu, 125, table_len)?;
    let range = usize::from(address)..usize::from(address + count);
    let words = if function == READ_INPUT_REGISTERS {
        if range.contains(&SCAN_COUNTER) {
            let advancing = t.setup.scan_advances.is_none_or(|n| t.scans < n);
            t.scans += 1;
            if advancing && t.coils[usize::from(ENABLE_COIL)] {
                for (travel, &w) in t.travel_counts.iter_mut().zip(&t.holding) {
                    *travel += f64::from(w as i16) / 32767.0 * COUNTS_PER_CONVERSION_AT_FULL_SCALE;
                }
            }
        }
        t.input_registers().to_vec()
    } else {
        t.holding.to_vec()
    };
    let mut out = vec![function, (2 * count) as u8];
    for w in &words[range] {
        out.extend(w.to_be_bytes());
    }
    Ok(out)
}

/// 0x05 (value 0xFF00 on, 0x0000 off, else 0x03), 0x06; the reply echoes the request. Returns
/// the value written (a coil as 0/1).
fn write_single(t: &mut Tables, pdu: &[u8]) -> Result<u16, u8> {
    let (address, value) = address_and_count(pdu)
        .filter(|_| pdu.len() == 5)
        .ok_or(ILLEGAL_DATA_VALUE)?;
    let a = usize::from(address);
    if pdu[0] == WRITE_SINGLE_REGISTER {
        *t.holding.get_mut(a).ok_or(ILLEGAL_DATA_ADDRESS)? = value;
        return Ok(value);
    }
    let on = match value {
        0xFF00 => true,
        0x0000 => false,
        _ => return Err(ILLEGAL_DATA_VALUE),
    };
    *t.coils.get_mut(a).ok_or(ILLEGAL_DATA_ADDRESS)? = on;
    Ok(u16::from(on))
}

/// 0x0F, 0x10: quantity and byte count checked (0x03), then the address (0x02); the reply
/// is address and quantity. Returns the values written (coils as 0/1).
fn write_multiple(t: &mut Tables, pdu: &[u8]) -> Result<Vec<u16>, u8> {
    let coils = pdu[0] == WRITE_MULTIPLE_COILS;
    let (address, count) = address_and_count(pdu).ok_or(ILLEGAL_DATA_VALUE)?;
    let (max_count, table_len, byte_count) = if coils {
        (0x07B0, COILS, usize::from(count).div_ceil(8))
    } else {
        (0x007B, HOLDING_REGISTERS, 2 * usize::from(count))
    };
    if count == 0
        || count > max_count
        || pdu.get(5).map(|&b| usize::from(b)) != Some(byte_count)
        || pdu.len() != 6 + byte_count
    {
        return Err(ILLEGAL_DATA_VALUE);
    }
    let a = usize::from(address);
    if a + usize::from(count) > table_len {
        return Err(ILLEGAL_DATA_ADDRESS);
    }
    let data = &pdu[6..];
    let values = (0..usize::from(count))
        .map(|i| {
            if coils {
                let on = (data[i / 8] >> (i % 8)) & 1 == 1;
                t.coils[a + i] = on;
                u16::from(on)
            } else {
                let w = be16(&data[2 * i..]);
                t.holding[a + i] = w;
                w
            }
        })
        .collect();
    Ok(values)
}

/// Fill `buf` from `stream`; false at the end of the connection or when told to stop.
fn read_full(stream: &mut TcpStream, buf: &mut [u8], stop: &AtomicBool) -> bool {
    let mut got = 0;
    while got < buf.len() {
        match stream.read(&mut buf[got..]) {
            Ok(0) => return false,
            Ok(n) => got += n,
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                if stop.load(Ordering::SeqCst) {
                    return false;
                }
            }
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(_) => return false,
        }
    }
    true
}

struct Shared {
    start: Instant,
    tables: Mutex<Tables>,
    log: Arc<Mutex<Vec<Logged>>>,
    stop: AtomicBool,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Serve one connection until it closes (or the DAQ stops).
fn serve_connection(mut stream: TcpStream, connection: usize, shared: &Shared) {
    let _ = stream.set_nodelay(true);
    if stream
        .set_read_timeout(Some(Duration::from_millis(20)))
        .is_err()
    {
        return;
    }
    loop {
        let mut mbap = [0u8; 7];
        if !read_full(&mut stream, &mut mbap, &shared.stop) {
            return;
        }
        let (protocol, length, unit_id) = (be16(&mbap[2..4]), be16(&mbap[4..6]), mbap[6]);
        // The length counts the unit id and the PDU; a PDU is 1..=253 bytes.
        if !(2..=254).contains(&length) {
            return;
        }
        let mut pdu = vec![0u8; usize::from(length) - 1];
        if !read_full(&mut stream, &mut pdu, &shared.stop) {
            return;
        }
        if protocol != 0 {
            // Not Modbus: discarded without a reply (Messaging Implementation Guide §3.1.3).
            continue;
        }
        let reply = {
            let mut t = lock(&shared.tables);
            let (reply, values) = answer(&mut t, &pdu);
            let (address, count) = match pdu[0] {
                WRITE_SINGLE_COIL | WRITE_SINGLE_REGISTER => {
                    address_and_count(&pdu).map_or((0, 0), |(a, _)| (a, 1))
                }
                _ => address_and_count(&pdu).unwrap_or((0, 0)),
            };
            lock(&shared.log).push(Logged {
                at: shared.start.elapsed(),
                connection,
                unit_id,
                function: pdu[0],
                address,
                count,
                values,
            });
            reply
        };
        let mut frame = Vec::with_capacity(7 + reply.len());
        frame.extend_from_slice(&mbap[0..4]);
        frame.extend(((reply.len() + 1) as u16).to_be_bytes());
        frame.push(unit_id);
        frame.extend(reply);
        if stream.write_all(&frame).is_err() {
            return;
        }
    }
}

/// The DAQ on a loopback port; stops and joins its threads when dropped.
struct Daq {
    addr: SocketAddr,
    shared: Arc<Shared>,
    accept: Option<JoinHandle<()>>,
}

impl Daq {
    /// No DAQ outlives a test by more than this.
    const HANG_GUARD: Duration = Duration::from_secs(180);

    fn start(setup: DaqSetup) -> Self {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind loopback");
        listener.set_nonblocking(true).expect("nonblocking");
        let addr = listener.local_addr().expect("local addr");
        let shared = Arc::new(Shared {
            start: Instant::now(),
            tables: Mutex::new(Tables {
                setup,
                holding: [0; HOLDING_REGISTERS],
                coils: [false; COILS],
                scans: 0,
                travel_counts: [0.0; 2],
            }),
            log: Arc::new(Mutex::new(Vec::new())),
            stop: AtomicBool::new(false),
        });
        let sh = shared.clone();
        let accept = std::thread::spawn(move || {
            let mut connections: Vec<JoinHandle<()>> = Vec::new();
            while !sh.stop.load(Ordering::SeqCst) && sh.start.elapsed() < Self::HANG_GUARD {
                match listener.accept() {
                    Ok((stream, _)) => {
                        let _ = stream.set_nonblocking(false);
                        let (id, sh) = (connections.len(), sh.clone());
                        connections.push(std::thread::spawn(move || {
                            serve_connection(stream, id, &sh);
                        }));
                    }
                    Err(_) => std::thread::sleep(Duration::from_millis(2)),
                }
            }
            sh.stop.store(true, Ordering::SeqCst);
            for c in connections {
                let _ = c.join();
            }
        });
        Self {
            addr,
            shared,
            accept: Some(accept),
        }
    }

    /// The request log, shared.
    fn log(&self) -> Arc<Mutex<Vec<Logged>>> {
        self.shared.log.clone()
    }

    /// Stop serving, join every thread and return the whole log.
    fn finish(mut self) -> Vec<Logged> {
        self.shutdown();
        lock(&self.shared.log).clone()
    }

    fn shutdown(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.accept.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Daq {
    fn drop(&mut self) {
        self.shutdown();
    }
}

// ---------------------------------------------------------------------------------------------
// The shipped map, the scenario and the binary
// ---------------------------------------------------------------------------------------------

/// Real-time runs must not share the CPU with each other.
static SERIAL: Mutex<()> = Mutex::new(());

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

struct ShippedMap {
    /// The map's text with `read_timeout_s` raised (see the module doc).
    text: String,
    unit_id: u8,
    stale_cycles: usize,
    m_per_count: f64,
    pa_per_count: f64,
}

fn toml_at<'a>(v: &'a toml::Value, path: &[&str]) -> &'a toml::Value {
    path.iter().fold(v, |v, k| {
        v.get(*k)
            .unwrap_or_else(|| panic!("paper-rig.toml has no {}", path.join(".")))
    })
}

/// The shipped map, read independently of the project's loader; fails if its layout is not
/// the one the DAQ serves.
fn shipped_map() -> ShippedMap {
    let text = std::fs::read_to_string(repo().join("assets/rig/paper-rig.toml")).expect("map");
    let v: toml::Value = toml::from_str(&text).expect("map is TOML");
    let int = |path: &[&str]| toml_at(&v, path).as_integer().expect("integer");
    let s = |path: &[&str]| toml_at(&v, path).as_str().expect("string").to_string();
    let table = |name: &str, i: usize| &toml_at(&v, &[name]).as_array().expect("array")[i];
    let layout = |name: &str, i: usize| {
        let t = table(name, i);
        (
            t["table"].as_str().expect("table").to_string(),
            t["address"].as_integer().expect("address"),
            t["type"].as_str().expect("type").to_string(),
        )
    };
    for i in 0..2 {
        assert_eq!(
            layout("position", i),
            ("input".into(), i as i64, "u16".into())
        );
        assert_eq!(
            layout("valve", i),
            ("holding".into(), i as i64, "i16".into())
        );
    }
    for i in 0..4 {
        assert_eq!(
            layout("pressure", i),
            ("input".into(), 2 + i as i64, "u16".into())
        );
    }
    assert_eq!(
        (s(&["heartbeat", "table"]), int(&["heartbeat", "address"])),
        ("input".into(), SCAN_COUNTER as i64)
    );
    assert_eq!(
        (s(&["enable", "table"]), int(&["enable", "address"])),
        ("coil".into(), i64::from(ENABLE_COIL))
    );
    assert_eq!(
        (s(&["estop", "table"]), int(&["estop", "address"])),
        ("discrete".into(), 0)
    );
    assert_eq!(toml_at(&v, &["estop", "active_when"]).as_bool(), Some(true));
    let shipped_timeout = "read_timeout_s = 0.01 ";
    assert!(
        text.contains(shipped_timeout),
        "the map's read_timeout_s moved"
    );
    ShippedMap {
        text: text.replace(shipped_timeout, "read_timeout_s = 0.5 "),
        unit_id: int(&["unit_id"]) as u8,
        stale_cycles: int(&["watchdog", "stale_cycles"]) as usize,
        m_per_count: table("position", 0)["m_per_count"]
            .as_float()
            .expect("m_per_count"),
        pa_per_count: table("pressure", 0)["pa_per_count"]
            .as_float()
            .expect("pa_per_count"),
    }
}

/// The scenario's control period and initial position [s, m].
fn scenario_period_and_start() -> (f64, f64) {
    let text =
        std::fs::read_to_string(repo().join("assets/scenarios/paper-rig.toml")).expect("scenario");
    let v: toml::Value = toml::from_str(&text).expect("scenario is TOML");
    let f = |path: &[&str]| toml_at(&v, path).as_float().expect("float");
    (f(&["control_period_s"]), f(&["reference", "initial_m"]))
}

/// Both rods at the scenario's start, 1 MPa in every chamber; the counter never stops.
fn daq_setup(map: &ShippedMap) -> DaqSetup {
    let (_, initial_m) = scenario_period_and_start();
    let y = (initial_m / map.m_per_count).round() as u16;
    let p = (1.0e6 / map.pa_per_count).round() as u16;
    DaqSetup {
        position_counts: [y, y],
        pressure_counts: [p; 4],
        scan_advances: None,
        estop_pressed_from: None,
        estop_reply_without_bits: false,
    }
}

struct RigRun {
    status: ExitStatus,
    stderr: String,
    out: PathBuf,
    _dir: tempfile::TempDir,
}

impl RigRun {
    /// timeseries.csv: the time column of every row.
    fn sample_times_s(&self) -> Vec<f64> {
        let csv = std::fs::read_to_string(self.out.join("timeseries.csv"))
            .unwrap_or_else(|e| panic!("timeseries.csv: {e}\nstderr:\n{}", self.stderr));
        let mut lines = csv.lines();
        assert!(
            lines.next().is_some_and(|h| h.starts_with("time_s,")),
            "timeseries.csv header"
        );
        lines
            .map(|l| {
                l.split(',')
                    .next()
                    .and_then(|t| t.parse().ok())
                    .unwrap_or_else(|| panic!("timeseries.csv row {l:?}"))
            })
            .collect()
    }

    fn trip(&self) -> serde_json::Value {
        let text = std::fs::read_to_string(self.out.join("trip.json"))
            .unwrap_or_else(|e| panic!("trip.json: {e}\nstderr:\n{}", self.stderr));
        serde_json::from_str(&text).expect("trip.json is JSON")
    }
}

/// `facetwin rig --map M --scenario assets/scenarios/paper-rig.toml --connect DAQ
/// --duration-s D --out DIR [--arm]`, as a user runs it.
fn run_rig(map: &ShippedMap, daq: &Daq, duration_s: f64, arm: bool) -> RigRun {
    const HANG_GUARD: Duration = Duration::from_secs(120);
    let dir = tempfile::tempdir().expect("tempdir");
    let map_path = dir.path().join("paper-rig.toml");
    std::fs::write(&map_path, &map.text).expect("map copy");
    let out = dir.path().join("out");
    let stderr_path = dir.path().join("stderr.txt");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_facetwin"));
    cmd.current_dir(repo())
        .arg("rig")
        .arg("--map")
        .arg(&map_path)
        .args(["--scenario", "assets/scenarios/paper-rig.toml"])
        .arg("--connect")
        .arg(daq.addr.to_string())
        .arg("--duration-s")
        .arg(duration_s.to_string())
        .arg("--out")
        .arg(&out)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&stderr_path).expect("stderr file"));
    if arm {
        cmd.arg("--arm");
    }
    let mut child = cmd.spawn().expect("facetwin starts");
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if started.elapsed() > HANG_GUARD {
            let _ = child.kill();
            let _ = child.wait();
            panic!("facetwin rig still running after {HANG_GUARD:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    RigRun {
        status,
        stderr: std::fs::read_to_string(&stderr_path).unwrap_or_default(),
        out,
        _dir: dir,
    }
}

// ---------------------------------------------------------------------------------------------
// Reading the log
// ---------------------------------------------------------------------------------------------

fn show(log: &[Logged]) -> String {
    log.iter()
        .map(|e| format!("{e:?}"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Log indices of the loop cycles (reads of the input block).
fn cycles(log: &[Logged]) -> Vec<usize> {
    (0..log.len()).filter(|&i| log[i].is_cycle()).collect()
}

fn assert_no_write(log: &[Logged], what: &str) {
    let writes: Vec<&Logged> = log.iter().filter(|e| e.is_write()).collect();
    assert!(
        writes.is_empty(),
        "{what}: unarmed, yet the DAQ received {} write request(s):\n{}",
        writes.len(),
        writes
            .iter()
            .map(|e| format!("{e:?}"))
            .collect::<Vec<_>>()
            .join("\n")
    );
}

/// Rows are the samples k = 0, 1, …, n − 1 at t = k·T.
fn assert_rows_are_consecutive_periods(times_s: &[f64], period_s: f64) {
    for (k, &t) in times_s.iter().enumerate() {
        assert!(
            (t - k as f64 * period_s).abs() < 1e-6,
            "timeseries.csv row {k} at t = {t} s, expected {} s",
            k as f64 * period_s
        );
    }
}

/// The first log index after `from` by which both valve registers have last been written 0
/// and the enable coil last been written off.
fn safe_state_written(log: &[Logged], from: usize) -> Option<usize> {
    let mut valve_zero = [false; HOLDING_REGISTERS];
    let mut enable_off = false;
    for (i, e) in log.iter().enumerate().skip(from + 1) {
        for (a, w) in e.registers_written() {
            if let Some(z) = valve_zero.get_mut(usize::from(a)) {
                *z = w == 0;
            }
        }
        for (a, b) in e.coils_written() {
            if a == ENABLE_COIL {
                enable_off = b == 0;
            }
        }
        if enable_off && valve_zero.iter().all(|&z| z) {
            return Some(i);
        }
    }
    None
}

/// After `from`, nothing drives a valve or switches the enable on.
fn assert_stays_safe(log: &[Logged], from: usize) {
    for e in &log[from + 1..] {
        assert!(
            e.registers_written().iter().all(|&(_, w)| w == 0)
                && e.coils_written().iter().all(|&(_, b)| b == 0),
            "an output was driven after the safe state: {e:?}"
        );
    }
}

fn assert_addressed_to(log: &[Logged], unit_id: u8) {
    assert!(
        log.iter().all(|e| e.unit_id == unit_id),
        "requests not addressed to unit {unit_id}:\n{}",
        show(log)
    );
}

// ---------------------------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------------------------

/// One client transaction over raw TCP: the reply's PDU, after checking its MBAP header.
fn transact(s: &mut TcpStream, transaction: u16, unit_id: u8, pdu: &[u8]) -> Vec<u8> {
    let mut frame = transaction.to_be_bytes().to_vec();
    frame.extend([0, 0]);
    frame.extend(((pdu.len() + 1) as u16).to_be_bytes());
    frame.push(unit_id);
    frame.extend_from_slice(pdu);
    s.write_all(&frame).expect("send");
    let mut mbap = [0u8; 7];
    s.read_exact(&mut mbap).expect("reply header");
    assert_eq!(be16(&mbap[0..2]), transaction, "transaction id echoed");
    assert_eq!(be16(&mbap[2..4]), 0, "protocol 0");
    assert_eq!(mbap[6], unit_id, "unit id echoed");
    let mut reply = vec![0u8; usize::from(be16(&mbap[4..6])) - 1];
    s.read_exact(&mut reply).expect("reply PDU");
    reply
}

#[test]
fn the_daq_answers_as_the_modbus_spec_says_and_logs_every_request() {
    let map = shipped_map();
    let setup = daq_setup(&map);
    let (y, p) = (setup.position_counts[0], setup.pressure_counts[0]);
    let daq = Daq::start(DaqSetup {
        scan_advances: Some(1),
        ..setup
    });
    let log = daq.log();
    let mut s = TcpStream::connect(daq.addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("hang guard");
    let words = |w: &[u16]| w.iter().flat_map(|w| w.to_be_bytes()).collect::<Vec<u8>>();
    let mut expect_input = vec![READ_INPUT_REGISTERS, 14];
    // First conversion: counter 1, dither 1.
    expect_input.extend(words(&[y + 1, y + 1, p, p, p, p, 1]));
    let cases: Vec<(Vec<u8>, Vec<u8>)> = vec![
        (vec![0x04, 0, 0, 0, 7], expect_input.clone()),
        // The counter stopped after one read: the same conversion again.
        (vec![0x04, 0, 0, 0, 7], expect_input),
        (vec![0x04, 0, 6, 0, 1], vec![0x04, 2, 0, 1]),
        (vec![0x04, 0, 7, 0, 1], vec![0x84, ILLEGAL_DATA_ADDRESS]),
        (vec![0x03, 0, 0, 0, 0], vec![0x83, ILLEGAL_DATA_VALUE]),
        (vec![0x03, 0, 0, 0, 126], vec![0x83, ILLEGAL_DATA_VALUE]),
        (vec![0x07], vec![0x87, ILLEGAL_FUNCTION]),
        (vec![0x2B, 0x0E, 1, 0], vec![0xAB, ILLEGAL_FUNCTION]),
        (vec![0x05, 0, 0, 0xFF, 0], vec![0x05, 0, 0, 0xFF, 0]),
        (vec![0x01, 0, 0, 0, 1], vec![0x01, 1, 1]),
        (vec![0x05, 0, 0, 0x12, 0x34], vec![0x85, ILLEGAL_DATA_VALUE]),
        (vec![0x05, 0, 1, 0xFF, 0], vec![0x85, ILLEGAL_DATA_ADDRESS]),
        (vec![0x0F, 0, 0, 0, 1, 1, 0], vec![0x0F, 0, 0, 0, 1]),
        (vec![0x01, 0, 0, 0, 1], vec![0x01, 1, 0]),
        (
            vec![0x0F, 0, 0, 0, 2, 1, 3],
            vec![0x8F, ILLEGAL_DATA_ADDRESS],
        ),
        (
            vec![0x10, 0, 0, 0, 2, 4, 0x12, 0x34, 0xFF, 0xFF],
            vec![0x10, 0, 0, 0, 2],
        ),
        (
            vec![0x03, 0, 0, 0, 2],
            vec![0x03, 4, 0x12, 0x34, 0xFF, 0xFF],
        ),
        (vec![0x06, 0, 1, 0, 0], vec![0x06, 0, 1, 0, 0]),
        (vec![0x03, 0, 1, 0, 1], vec![0x03, 2, 0, 0]),
        (vec![0x06, 0, 2, 0, 0], vec![0x86, ILLEGAL_DATA_ADDRESS]),
        (
            vec![0x10, 0, 1, 0, 2, 4, 0, 0, 0, 0],
            vec![0x90, ILLEGAL_DATA_ADDRESS],
        ),
        (
            vec![0x10, 0, 0, 0, 1, 3, 0, 0],
            vec![0x90, ILLEGAL_DATA_VALUE],
        ),
        (vec![0x02, 0, 0, 0, 1], vec![0x02, 1, 0]),
        (vec![0x02, 0, 1, 0, 1], vec![0x82, ILLEGAL_DATA_ADDRESS]),
    ];
    for (i, (request, reply)) in cases.iter().enumerate() {
        let got = transact(&mut s, 0x1000 + i as u16, map.unit_id, request);
        assert_eq!(&got, reply, "request {request:02X?}");
    }
    drop(s);
    let logged = lock(&log).clone();
    let functions: Vec<u8> = logged.iter().map(|e| e.function).collect();
    let sent: Vec<u8> = cases.iter().map(|(r, _)| r[0]).collect();
    assert_eq!(functions, sent, "every request logged, in order");
    assert_eq!(
        logged[8].values,
        vec![1],
        "coil write logged with its value"
    );
    assert_eq!(logged[15].values, vec![0x1234, 0xFFFF]);
    assert_eq!((logged[15].address, logged[15].count), (0, 2));
    assert_eq!(cycles(&logged), vec![0, 1, 2]);
    daq.finish();
}

#[test]
fn unarmed_rig_run_sends_no_write_and_records_every_period() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let map = shipped_map();
    let (period_s, _) = scenario_period_and_start();
    let duration_s = 0.5;
    let daq = Daq::start(daq_setup(&map));
    let run = run_rig(&map, &daq, duration_s, false);
    let log = daq.finish();
    let cycle_at = cycles(&log);
    let last_cycle = *cycle_at.last().expect("the rig read the DAQ");
    assert_no_write(&log[..=last_cycle], "during the run");
    assert_no_write(&log[last_cycle..], "at the end of the run");
    assert!(
        run.status.success(),
        "{}; stderr:\n{}",
        run.status,
        run.stderr
    );
    assert_addressed_to(&log, map.unit_id);
    let samples = (duration_s / period_s).round() as usize + 1;
    let times_s = run.sample_times_s();
    assert_eq!(times_s.len(), samples, "one row per control period");
    assert_rows_are_consecutive_periods(&times_s, period_s);
    assert_eq!(
        cycle_at.len(),
        samples,
        "one read of the input block per row"
    );
    assert!(run.out.join("metrics.json").is_file());
    assert!(run.out.join("loop_timing.csv").is_file());
    assert!(!run.out.join("trip.json").exists());
}

#[test]
fn unarmed_rig_run_stops_on_a_stale_counter_without_writing() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let map = shipped_map();
    let (period_s, _) = scenario_period_and_start();
    let advances = 40;
    let daq = Daq::start(DaqSetup {
        scan_advances: Some(advances),
        ..daq_setup(&map)
    });
    let run = run_rig(&map, &daq, 2.0, false);
    let log = daq.finish();
    assert_no_write(&log, "after a stale trip");
    assert!(
        !run.status.success(),
        "a stopped scan counter must fail the run; stderr:\n{}",
        run.stderr
    );
    assert!(
        run.stderr.contains("stale"),
        "the fault is reported; stderr:\n{}",
        run.stderr
    );
    let trip = run.trip();
    assert!(trip["reason"].get("Stale").is_some(), "{trip}");
    let cycle_at = cycles(&log);
    // The trip cycle read its input block but records no sample.
    let times_s = run.sample_times_s();
    assert_eq!(
        times_s.len() + 1,
        cycle_at.len(),
        "every sample up to the trip"
    );
    assert_eq!(trip["sample"].as_u64(), Some(times_s.len() as u64));
    assert_rows_are_consecutive_periods(&times_s, period_s);
    assert_eq!(
        cycle_at.len(),
        advances as usize + map.stale_cycles,
        "tripped after stale_cycles unchanged reads"
    );
}

#[test]
fn armed_run_drives_the_outputs_safe_within_stale_cycles_plus_one_of_a_stopped_counter() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let map = shipped_map();
    let (period_s, _) = scenario_period_and_start();
    // 1.2 s: the reference starts moving at 1.0 s, so the valves are being driven.
    let advances: usize = 240;
    let daq = Daq::start(DaqSetup {
        scan_advances: Some(advances as u32),
        ..daq_setup(&map)
    });
    let run = run_rig(&map, &daq, 3.0, true);
    let log = daq.finish();
    assert_addressed_to(&log, map.unit_id);
    let cycle_at = cycles(&log);
    assert!(
        cycle_at.len() > advances,
        "the run ended before the counter stopped ({} cycles); stderr:\n{}",
        cycle_at.len(),
        run.stderr
    );
    let last_advance = cycle_at[advances - 1];
    assert!(
        log[..last_advance]
            .iter()
            .any(|e| e.registers_written().iter().any(|&(_, w)| w != 0)),
        "the valves were driven before the fault"
    );
    let safe_at = safe_state_written(&log, last_advance).unwrap_or_else(|| {
        panic!(
            "valves 0 V and enable off never written after the last advance; log tail:\n{}",
            show(&log[last_advance..])
        )
    });
    let cycles_to_safe = cycle_at
        .iter()
        .filter(|&&i| i > last_advance && i < safe_at)
        .count();
    println!(
        "stale_cycles = {}: safe state written {cycles_to_safe} loop cycles after the last \
         counter advance",
        map.stale_cycles
    );
    assert!(
        cycles_to_safe <= map.stale_cycles + 1,
        "safe state {cycles_to_safe} loop cycles after the last advance > stale_cycles + 1 = {}",
        map.stale_cycles + 1
    );
    assert_stays_safe(&log, safe_at);
    assert!(
        !run.status.success(),
        "a stopped scan counter must fail the run; stderr:\n{}",
        run.stderr
    );
    let times_s = run.sample_times_s();
    assert_eq!(
        times_s.len() + 1,
        cycle_at.len(),
        "every sample up to the trip"
    );
    assert_rows_are_consecutive_periods(&times_s, period_s);
    let trip = run.trip();
    assert_eq!(trip["sample"].as_u64(), Some(times_s.len() as u64));
    assert!(trip["reason"].get("Stale").is_some(), "{trip}");
    assert!(
        trip["message"]
            .as_str()
            .is_some_and(|m| m.contains("stale")),
        "{trip}"
    );
}

/// Loop cycles of the armed runs before the e-stop is pressed (0.5 s: the rods are still).
const ESTOP_AT_CYCLE: u32 = 100;

/// The e-stop read that tripped the armed run at `ESTOP_AT_CYCLE`, and the safe state written
/// after it.
fn assert_estop_trip(run: &RigRun, log: &[Logged], what: &str) {
    assert!(
        !run.status.success(),
        "{what}: the run did not stop on the e-stop; stderr:\n{}",
        run.stderr
    );
    let trip = run.trip();
    assert_eq!(trip["reason"].as_str(), Some("EStop"), "{what}: {trip}");
    let sample = u64::from(ESTOP_AT_CYCLE - 1);
    assert_eq!(trip["sample"].as_u64(), Some(sample), "{what}: {trip}");
    assert_eq!(
        run.sample_times_s().len() as u64,
        sample,
        "{what}: every sample before the e-stop recorded"
    );
    let cycle_at = cycles(log);
    let estop_read = (cycle_at[ESTOP_AT_CYCLE as usize - 1]..log.len())
        .find(|&i| log[i].function == READ_DISCRETE_INPUTS)
        .expect("the e-stop was read");
    assert!(
        log[..estop_read]
            .iter()
            .any(|e| !e.coils_written().is_empty()),
        "{what}: the run was armed before the e-stop"
    );
    let safe_at = safe_state_written(log, estop_read)
        .unwrap_or_else(|| panic!("{what}: no safe state after the e-stop:\n{}", show(log)));
    let cycles_to_safe = cycle_at
        .iter()
        .filter(|&&i| i > estop_read && i < safe_at)
        .count();
    assert_eq!(cycles_to_safe, 0, "{what}: safe state in the same cycle");
    assert_stays_safe(log, safe_at);
}

#[test]
fn armed_run_stops_on_a_pressed_estop() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let map = shipped_map();
    let daq = Daq::start(DaqSetup {
        estop_pressed_from: Some(ESTOP_AT_CYCLE),
        ..daq_setup(&map)
    });
    let run = run_rig(&map, &daq, 2.0, true);
    let log = daq.finish();
    assert_estop_trip(&run, &log, "e-stop bit set");
}

#[test]
fn an_estop_reply_without_bits_counts_as_pressed() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let map = shipped_map();
    let daq = Daq::start(DaqSetup {
        estop_pressed_from: Some(ESTOP_AT_CYCLE),
        estop_reply_without_bits: true,
        ..daq_setup(&map)
    });
    let run = run_rig(&map, &daq, 2.0, true);
    let log = daq.finish();
    assert_estop_trip(&run, &log, "e-stop reply with byte count 0");
}

#[test]
fn an_estop_pressed_before_arming_refuses_to_arm_and_writes_nothing() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let map = shipped_map();
    let daq = Daq::start(DaqSetup {
        estop_pressed_from: Some(0),
        ..daq_setup(&map)
    });
    let run = run_rig(&map, &daq, 0.5, true);
    let log = daq.finish();
    assert!(!run.status.success(), "stderr:\n{}", run.stderr);
    let trip = run.trip();
    assert_eq!(trip["reason"].as_str(), Some("EStop"), "{trip}");
    assert_eq!(trip["sample"].as_u64(), Some(0), "{trip}");
    assert_eq!(trip["armed"].as_bool(), Some(false), "{trip}");
    assert!(run.stderr.contains("nothing was written"), "{}", run.stderr);
    assert_no_write(&log, "an e-stop pressed before arming");
}
