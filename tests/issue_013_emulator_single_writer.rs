//! The rig emulator takes one writer at a time: while the first connection that wrote is open,
//! another connection's writes are refused with exception 0x06 (server device busy) and change
//! nothing, while its reads are served and a write that only drives the outputs safe (0 V,
//! enable off) still lands; once the writer disconnects, the next connection to write becomes
//! the writer.
//!
//! Two tokio-modbus sync clients on loopback. The emulator notices a closed connection
//! asynchronously, so the hand-over after the first disconnects is awaited by retrying the
//! second's write (bounded; the wait is a hang guard, never asserted on).

use facetwin::backend::modbus::{ChannelMap, Clocking, Emulator, EmulatorConfig};
use facetwin::scenario::Scenario;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;
use tokio_modbus::client::sync::{self, Reader, Writer};
use tokio_modbus::{ExceptionCode, Slave};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn start() -> (ChannelMap, Emulator) {
    let map = ChannelMap::load(&repo().join("assets/rig/paper-rig.toml")).expect("shipped map");
    let scenario =
        Scenario::load(&repo().join("assets/scenarios/paper-rig.toml")).expect("scenario");
    let emu = Emulator::start(EmulatorConfig {
        map: map.clone(),
        scenario,
        listen: SocketAddr::from(([127, 0, 0, 1], 0)),
        // Nothing here depends on the plant moving.
        clocking: Clocking::Lockstep,
        latency_s: 0.0,
        faults: Vec::new(),
    })
    .expect("emulator on loopback");
    (map, emu)
}

fn client(map: &ChannelMap, emu: &Emulator) -> sync::Context {
    let hang_guard = Some(Duration::from_secs(5));
    let mut ctx = sync::tcp::connect_slave_with_timeout(emu.addr(), Slave(map.unit_id), hang_guard)
        .expect("connect");
    ctx.set_timeout(hang_guard);
    ctx
}

/// The valve counts of `u_v` volts on both valves.
fn valve_words(map: &ChannelMap, u_v: f64) -> Vec<u16> {
    map.valves
        .iter()
        .map(|v| v.channel.encode_si(u_v, map.word_order)[0])
        .collect()
}

fn busy<T: std::fmt::Debug>(r: tokio_modbus::Result<T>, what: &str) {
    match r {
        Ok(Err(ExceptionCode::ServerDeviceBusy)) => {}
        other => panic!("{what}: expected exception 0x06 (server device busy), got {other:?}"),
    }
}

fn ok<T: std::fmt::Debug>(r: tokio_modbus::Result<T>, what: &str) -> T {
    match r {
        Ok(Ok(v)) => v,
        other => panic!("{what}: expected success, got {other:?}"),
    }
}

/// The emulator with the addresses and valve words the test writes.
struct Rig {
    map: ChannelMap,
    emu: Emulator,
    /// The first valve register.
    valves: u16,
    /// The enable coil.
    enable: u16,
    one_v: Vec<u16>,
    two_v: Vec<u16>,
    minus_v: Vec<u16>,
}

impl Rig {
    fn start() -> Self {
        let (map, emu) = start();
        Self {
            valves: map.valves[0].channel.register.address,
            enable: map.enable.expect("the map has an enable coil").address,
            one_v: valve_words(&map, 1.0),
            two_v: valve_words(&map, 2.0),
            minus_v: valve_words(&map, -3.0),
            map,
            emu,
        }
    }

    fn client(&self) -> sync::Context {
        client(&self.map, &self.emu)
    }
}

#[test]
fn a_second_client_reads_but_cannot_write_until_the_writer_disconnects() {
    let rig = Rig::start();
    let mut first = rig.client();
    let mut second = rig.client();
    first_client_becomes_the_writer(&rig, &mut first, &mut second);
    second_client_is_refused_but_served_reads(&rig, &mut second);
    writer_writes_and_safe_writes_go_through(&rig, &mut first, &mut second);
    second_client_takes_over_once_the_writer_goes(&rig, first, &mut second);
    rig.emu.stop();
}

/// Both connected, nobody has written yet; the first to write becomes the writer.
fn first_client_becomes_the_writer(
    rig: &Rig,
    first: &mut sync::Context,
    second: &mut sync::Context,
) {
    ok(
        second.read_holding_registers(rig.valves, 2),
        "read before any write",
    );
    assert_eq!(rig.emu.snapshot().writer, None);

    ok(
        first.write_multiple_registers(rig.valves, &rig.one_v),
        "first client's valve write",
    );
    ok(
        first.write_single_coil(rig.enable, true),
        "first client's enable",
    );
    assert!(
        rig.emu.snapshot().writer.is_some(),
        "the first client writes"
    );
}

/// The second client's writes are refused and change nothing; its reads are served and show
/// the first client's values.
fn second_client_is_refused_but_served_reads(rig: &Rig, second: &mut sync::Context) {
    let (map, valves, enable) = (&rig.map, rig.valves, rig.enable);
    busy(
        second.write_multiple_registers(valves, &rig.minus_v),
        "second client's valve write",
    );
    busy(
        second.write_single_register(valves + 1, rig.minus_v[1]),
        "second client's single register",
    );
    busy(
        second.write_single_coil(enable, true),
        "second client's enable on",
    );
    assert_eq!(
        ok(
            second.read_holding_registers(valves, 2),
            "second client's read"
        ),
        rig.one_v
    );
    assert_eq!(ok(second.read_coils(enable, 1), "read enable"), vec![true]);
    let inputs = ok(
        second.read_input_registers(map.read_blocks[0].start, map.read_blocks[0].count),
        "second client's sensor read",
    );
    assert_eq!(inputs.len(), usize::from(map.read_blocks[0].count));
    let snap = rig.emu.snapshot();
    assert_eq!(snap.refused_writes, 3);
    assert!(snap.enabled);
    assert!(
        snap.valve_registers_v
            .iter()
            .all(|&u| (u - 1.0).abs() < 1e-3),
        "{:?}",
        snap.valve_registers_v
    );
}

/// The writer's writes go on going through; driving the outputs safe is never refused, and
/// takes nothing from the writer.
fn writer_writes_and_safe_writes_go_through(
    rig: &Rig,
    first: &mut sync::Context,
    second: &mut sync::Context,
) {
    let (valves, enable) = (rig.valves, rig.enable);
    ok(
        first.write_multiple_registers(valves, &rig.two_v),
        "first client's second write",
    );
    assert_eq!(
        ok(first.read_holding_registers(valves, 2), "read"),
        rig.two_v
    );

    ok(
        second.write_multiple_registers(valves, &valve_words(&rig.map, 0.0)),
        "second client's 0 V",
    );
    ok(
        second.write_single_coil(enable, false),
        "second client's enable off",
    );
    let snap = rig.emu.snapshot();
    assert!(snap.valve_registers_v.iter().all(|&u| u == 0.0) && !snap.enabled);
    busy(
        second.write_multiple_registers(valves, &rig.minus_v),
        "second client after its safe write",
    );
    ok(
        first.write_multiple_registers(valves, &rig.one_v),
        "first client after the safe write",
    );
}

/// The writer goes; the second may write once the emulator has seen the connection close, and
/// then it is the writer and a newcomer is refused.
fn second_client_takes_over_once_the_writer_goes(
    rig: &Rig,
    first: sync::Context,
    second: &mut sync::Context,
) {
    let (valves, enable) = (rig.valves, rig.enable);
    drop(first);
    let mut landed = false;
    for _ in 0..500 {
        match second.write_multiple_registers(valves, &rig.minus_v) {
            Ok(Ok(())) => {
                landed = true;
                break;
            }
            Ok(Err(ExceptionCode::ServerDeviceBusy)) => {
                std::thread::sleep(Duration::from_millis(10));
            }
            other => panic!("second client's write after the first left: {other:?}"),
        }
    }
    assert!(landed, "the writer's close was never noticed");
    assert_eq!(
        ok(second.read_holding_registers(valves, 2), "read back"),
        rig.minus_v
    );
    let mut third = rig.client();
    busy(
        third.write_multiple_registers(valves, &rig.one_v),
        "third client's write",
    );
    ok(
        second.write_single_coil(enable, true),
        "second client's enable",
    );
}
