//! Adding a controller is one file plus one registry line: the test controller
//! `dummy` (model/src/controller/dummy.rs and one line of the list in
//! model/src/controller/mod.rs, behind the `dummy-controller` feature) is found
//! by every front end: the CLI listing, the scenario config, a simulation, the
//! FMU's variable table, the bridge's parameters (over MAVLink) and compare's
//! gain table.
//!
//! Run with `cargo test --release --workspace --features rotorsim/dummy-controller --test dummy_controller`.
#![cfg(feature = "dummy-controller")]

mod common;

use std::net::UdpSocket;
use std::process::Stdio;
use std::time::{Duration, Instant};

use mavlink::dialects::common::{MavMessage, PARAM_REQUEST_LIST_DATA};
use mavlink::{MavlinkVersion, Message};
use rotorsim_model::controller::{self, REGISTRY};
use rotorsim_model::cosim;
use rotorsim_model::scenario::Scenario;

use common::rotorsim;

#[test]
fn registry_lists_dummy_last_and_the_cli_shows_it() {
    let last = REGISTRY.last().unwrap();
    assert_eq!(last.name, "dummy");
    assert_eq!(controller::index_of("dummy"), Some(REGISTRY.len() - 1));
    let out = rotorsim().arg("controllers").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.lines().any(|l| l.contains("dummy")
            && l.trim_start()
                .starts_with(&(REGISTRY.len() - 1).to_string())),
        "{text}"
    );
}

#[test]
fn scenario_config_has_its_gain_table_and_names_its_fields() {
    let s = Scenario::from_toml(
        "preset = \"hover\"\n[controller]\nname = \"dummy\"\n[controller.dummy]\nkp_z = 5.0\n",
    )
    .unwrap();
    assert_eq!(s.controller.dummy.kp_z, 5.0);
    let e = Scenario::from_toml("[controller.dummy]\nkd_z = -1.0\n").unwrap_err();
    assert_eq!(e.field, "controller.dummy.kd_z", "{e}");
    // a scenario runs with it (it holds altitude; it applies no torque)
    let dir = tempfile::tempdir().unwrap();
    let out = rotorsim()
        .args([
            "simulate",
            "--scenario",
            "hover",
            "--controller",
            "dummy",
            "--duration",
            "5",
            "--json",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    common::assert_ok(&out);
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["controller"], "dummy");
    assert_eq!(j["status"], "ok");
}

#[test]
fn fmu_variable_table_enumerates_it_and_has_its_gains() {
    for name in ["Quadrotor", "DualNnSmc"] {
        let info = (cosim::model(name).unwrap().info)();
        let ctrl = &info.vars[info.index_of("controller").unwrap()];
        assert_eq!(ctrl.max, (REGISTRY.len() - 1) as f64, "{name}");
        assert!(
            ctrl.description
                .contains(&format!("{} = dummy", REGISTRY.len() - 1)),
            "{}",
            ctrl.description
        );
        for g in ["dummy.kp_z", "dummy.kd_z", "dummy.az_cmd"] {
            assert!(info.index_of(g).is_some(), "{name} lacks {g}");
        }
    }
}

#[test]
fn compare_prints_its_gain_table() {
    let dir = tempfile::tempdir().unwrap();
    let results = dir.path().join("results.md");
    let out = rotorsim()
        .args([
            "compare",
            "--controllers",
            "dummy,pd",
            "--scenario",
            "hover",
            "--out",
        ])
        .arg(dir.path())
        .arg("--results")
        .arg(&results)
        .output()
        .unwrap();
    common::assert_ok(&out);
    let md = std::fs::read_to_string(&results).unwrap();
    assert!(md.contains("<code>dummy</code> gains"), "{md}");
    assert!(
        md.contains("| kp_z | 4 | 1/s2 | Altitude proportional gain |"),
        "{md}"
    );
}

/// The bridge started with `--controller dummy` offers exactly the dummy's gains
/// as `RC_*` parameters, read with PARAM_REQUEST_LIST like a ground station does.
#[test]
fn bridge_offers_its_gains_as_parameters() {
    let gcs = UdpSocket::bind("127.0.0.1:0").unwrap();
    let api = UdpSocket::bind("127.0.0.1:0").unwrap();
    gcs.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let mut child = rotorsim()
        .args([
            "bridge",
            "--controller",
            "dummy",
            "--no-realtime",
            "--duration",
            "20",
        ])
        .arg("--gcs")
        .arg(gcs.local_addr().unwrap().to_string())
        .arg("--api")
        .arg(api.local_addr().unwrap().to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let header = mavlink::MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 0,
    };
    let mut buf = [0u8; 512];
    let mut bridge_addr = None;
    let mut ids = std::collections::BTreeSet::new();
    let mut total = None;
    let deadline = Instant::now() + Duration::from_secs(15);
    while Instant::now() < deadline {
        if let Some(addr) = bridge_addr {
            if total.is_none() || ids.len() < total.unwrap_or(0) {
                // ask (again) until the whole list has arrived
                let mut out = Vec::new();
                let req = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
                    target_system: 1,
                    target_component: 1,
                });
                mavlink::write_v2_msg(&mut out, header, &req).unwrap();
                gcs.send_to(&out, addr).unwrap();
            }
        }
        let Ok((n, from)) = gcs.recv_from(&mut buf) else {
            continue;
        };
        bridge_addr.get_or_insert(from);
        for msg in v2_messages(&buf[..n]) {
            if let MavMessage::PARAM_VALUE(p) = msg {
                let id: String = p
                    .param_id
                    .iter()
                    .take_while(|&&c| c != 0)
                    .map(|&c| c as char)
                    .collect();
                ids.insert(id);
                total = Some(p.param_count as usize);
            }
        }
        if total.is_some_and(|t| ids.len() >= t) {
            break;
        }
    }
    let _ = child.kill();
    let _ = child.wait();
    let rc: Vec<&String> = ids.iter().filter(|i| i.starts_with("RC_")).collect();
    assert_eq!(rc, ["RC_KD_Z", "RC_KP_Z"], "all parameters seen: {ids:?}");
}

/// The MAVLink 2 messages of one datagram (frame layout of the MAVLink 2
/// serialisation: STX 0xFD, len, incompat, compat, seq, sys, comp, msgid[3],
/// payload, crc[2], optional 13-byte signature).
fn v2_messages(mut d: &[u8]) -> Vec<MavMessage> {
    let mut v = Vec::new();
    while d.len() >= 12 && d[0] == 0xFD {
        let len = d[1] as usize;
        let signed = d[2] & 1 != 0;
        let msgid = u32::from_le_bytes([d[7], d[8], d[9], 0]);
        let end = 10 + len + 2 + if signed { 13 } else { 0 };
        if d.len() < end {
            break;
        }
        if let Ok(m) = MavMessage::parse(MavlinkVersion::V2, msgid, &d[10..10 + len]) {
            v.push(m);
        }
        d = &d[end..];
    }
    v
}
