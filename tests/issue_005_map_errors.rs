//! A channel map with a bad address, type, table or scale is rejected with an error that names
//! the file and the key (or the parser's line), and the shipped map loads.

use facetwin::backend::modbus::map::{ChannelMap, MapError, Table, ValueType};
use std::path::{Path, PathBuf};

fn shipped() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/rig/paper-rig.toml")
}

fn shipped_text() -> String {
    std::fs::read_to_string(shipped()).expect("shipped map readable")
}

fn load(text: &str) -> Result<ChannelMap, MapError> {
    ChannelMap::from_toml(text, Path::new("bad-rig.toml"))
}

fn message(text: &str) -> String {
    match load(text) {
        Ok(_) => panic!("map should be rejected"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn shipped_map_loads_with_the_paper_rig_layout() {
    let m = ChannelMap::load(&shipped()).expect("shipped map is valid");
    assert_eq!(m.cylinders(), 2);
    assert_eq!(m.valves.len(), 2);
    assert!(m.pressures.iter().all(|p| p.is_some()));
    assert!(m.enable.is_some() && m.estop.is_some() && m.heartbeat.is_some());
    assert_eq!(m.period_s, 0.005);
    // 16 bits over 0.3 m.
    assert!((m.position_step_m(0) - 0.3 / 65535.0).abs() < 1e-15);
    // All sensors in one input-register read.
    assert_eq!(m.read_blocks.len(), 1);
    assert_eq!(m.read_blocks[0].table, Table::Input);
    assert_eq!(m.read_blocks[0].count, 7);
}

#[test]
fn overlapping_address_names_both_channels() {
    let text = shipped_text().replacen(
        "address = 1\ntype = \"u16\"",
        "address = 0\ntype = \"u16\"",
        1,
    );
    let msg = message(&text);
    assert!(msg.contains("bad-rig.toml"), "{msg}");
    assert!(msg.contains("position[2].address"), "{msg}");
    assert!(msg.contains("already used by `position[1]`"), "{msg}");
}

#[test]
fn address_past_the_end_is_rejected() {
    let text = shipped_text().replacen(
        "address = 1\ntype = \"u16\"",
        "address = 65535\ntype = \"u32\"",
        1,
    );
    let msg = message(&text);
    assert!(msg.contains("position[2].address"), "{msg}");
    assert!(msg.contains("65535"), "{msg}");
}

#[test]
fn negative_address_is_a_parse_error_with_line() {
    let text = shipped_text().replacen("address = 1\n", "address = -1\n", 1);
    let msg = message(&text);
    assert!(msg.contains("bad-rig.toml"), "{msg}");
    assert!(msg.contains("line"), "{msg}");
}

#[test]
fn unknown_type_is_a_parse_error_naming_the_value() {
    let text = shipped_text().replacen("type = \"i16\"", "type = \"i12\"", 1);
    let msg = message(&text);
    assert!(msg.contains("bad-rig.toml"), "{msg}");
    assert!(msg.contains("i12"), "{msg}");
    assert!(msg.contains("line"), "{msg}");
}

#[test]
fn valve_in_a_read_only_table_is_rejected() {
    let text = shipped_text().replacen(
        "name = \"u1\"\ntable = \"holding\"",
        "name = \"u1\"\ntable = \"input\"",
        1,
    );
    let msg = message(&text);
    assert!(msg.contains("valve[1].table"), "{msg}");
}

#[test]
fn enable_must_be_a_coil() {
    let text = shipped_text().replacen(
        "[enable]\ntable = \"coil\"",
        "[enable]\ntable = \"holding\"",
        1,
    );
    let msg = message(&text);
    assert!(msg.contains("enable.table"), "{msg}");
}

#[test]
fn zero_scale_and_unknown_key_are_rejected() {
    let text = shipped_text().replacen(
        "m_per_count = 4.577706569008927e-6   # 0.3 m / 65535",
        "m_per_count = 0.0",
        1,
    );
    assert!(message(&text).contains("position[1].m_per_count"));
    let text = shipped_text().replacen("unit_id = 1", "unit_id = 1\nunit = 2", 1);
    let msg = message(&text);
    assert!(
        msg.contains("unknown field") && msg.contains("unit"),
        "{msg}"
    );
}

#[test]
fn one_chamber_sensor_only_is_rejected() {
    let cut = shipped_text();
    let start = cut
        .find("[[pressure]]\ncylinder = 2\nchamber = \"rod\"")
        .expect("block");
    let end = start + cut[start..].find("[heartbeat]").expect("next table");
    let text = format!("{}{}", &cut[..start], &cut[end..]);
    let msg = message(&text);
    assert!(msg.contains("cylinder 2 has one chamber"), "{msg}");
}

#[test]
fn sixteen_bit_encoding_round_trips_within_half_a_count() {
    let m = ChannelMap::load(&shipped()).expect("valid");
    let ch = &m.positions[0].channel;
    assert_eq!(ch.register.value_type, ValueType::U16);
    let q = m.position_step_m(0);
    for k in 0..1000 {
        let y = 0.3 * k as f64 / 999.0;
        let back = ch.read_si(&ch.encode_si(y, m.word_order), m.word_order);
        assert!((back - y).abs() <= 0.5 * q + 1e-15, "{y} -> {back}");
    }
    // Saturation at the ends of the type's range.
    assert_eq!(ch.encode_si(0.5, m.word_order)[0], u16::MAX);
    assert_eq!(ch.encode_si(-0.1, m.word_order)[0], 0);
    let v = &m.valves[0].channel;
    let w = v.encode_si(-10.0, m.word_order);
    assert!((v.read_si(&w, m.word_order) + 10.0).abs() < 1e-9);
}
