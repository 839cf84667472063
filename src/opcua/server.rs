//! The OPC UA server of a face run: its own tokio runtime (two worker threads) serving the
//! address space, fed snapshots by the simulation thread through a `watch` channel (the
//! simulation only ever replaces the latest snapshot, it never waits on the server), and
//! handing the alignment inputs a client writes back through a `std` channel.

use super::address_space::{self, FaceLayout, Namespaces, NodeIds};
use super::error::OpcUaError;
use super::offsets::{LongwallShieldOffsetDataType, MiningTypeLoader};
use super::settings::OpcUaSettings;
use super::snapshot::FaceSnapshot;
use super::users::read_users;
use crate::face::world::PITCH_M;
use crate::face::{FaceInput, FaceObserver, FaceSim};
use crate::output::OutputError;
use opcua::server::node_manager::memory::{simple_node_manager_imports, SimpleNodeManager};
use opcua::server::{
    ServerBuilder, ServerEndpoint, ServerHandle, ServerUserToken, ANONYMOUS_USER_TOKEN_ID,
};
use opcua::types::{
    DataValue, DateTime, ExtensionObject, NodeId, NumericRange, StatusCode, Variant,
};
use std::sync::{mpsc, Arc, Mutex};
use tokio::sync::watch;

/// Largest offset from the face line a client may ask for [m].
pub const MAX_OFFSET_M: f64 = 0.5;

/// The server of one face run; a [`FaceObserver`] of it.
pub struct OpcUaServer {
    runtime: Option<tokio::runtime::Runtime>,
    handle: ServerHandle,
    snapshots: watch::Sender<Option<Arc<FaceSnapshot>>>,
    inputs: mpsc::Receiver<FaceInput>,
    period_s: f64,
    /// The next publication's index k (due at k · period).
    next_k: u64,
    url: String,
}

/// What the write callbacks share: the offsets a client wrote, not yet handed in.
#[derive(Debug, Default)]
struct AlignmentInputs {
    offsets: Vec<LongwallShieldOffsetDataType>,
    sequence_number: u16,
}

impl OpcUaServer {
    /// Start serving `sim` as `settings` say; returns once the endpoint is bound.
    pub fn start(settings: &OpcUaSettings, sim: &FaceSim) -> Result<Self, OpcUaError> {
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .thread_name("facetwin-opcua")
            .enable_all()
            .build()
            .map_err(OpcUaError::Runtime)?;
        let builder = configure(settings)?;
        let (server, handle) = runtime
            .block_on(async { builder.build() })
            .map_err(OpcUaError::Server)?;
        let manager = handle
            .node_managers()
            .get_of_type::<SimpleNodeManager>()
            .ok_or_else(|| OpcUaError::Server("no node manager for the face".to_string()))?;
        let ns = Namespaces::resolve(|uri| handle.get_namespace_index(uri))?;
        let layout = FaceLayout {
            shields: sim.cfg.supports,
            shield_width_m: PITCH_M,
        };
        let ids = {
            let mut space = manager.address_space().write();
            address_space::set_default_encoding(&mut space, ns);
            address_space::add_face(&mut space, ns, layout)
        };
        let (input_tx, inputs) = mpsc::channel();
        let shared = Arc::new(Mutex::new(AlignmentInputs::default()));
        add_write_callbacks(&manager, &ids, layout.shields, &shared, input_tx);
        let listener = runtime
            .block_on(tokio::net::TcpListener::bind((
                settings.host.as_str(),
                settings.port,
            )))
            .map_err(|source| OpcUaError::Bind {
                url: settings.url.clone(),
                source,
            })?;
        runtime.spawn(async move {
            if let Err(e) = server.run_with(listener).await {
                tracing::error!("OPC UA server stopped: {e}");
            }
        });
        let (snapshots, rx) = watch::channel(None);
        runtime.spawn(publish(rx, manager, handle.clone(), ids, shared));
        tracing::info!("serving the face over OPC UA on {}", settings.url);
        Ok(Self {
            runtime: Some(runtime),
            handle,
            snapshots,
            inputs,
            period_s: 1.0 / settings.rate_hz,
            next_k: 0,
            url: settings.url.clone(),
        })
    }

    /// The endpoint URL.
    pub fn url(&self) -> &str {
        &self.url
    }

    /// Replace the latest snapshot with `sim` now (never waits on the server).
    fn publish(&mut self, sim: &FaceSim) {
        self.snapshots
            .send_replace(Some(Arc::new(FaceSnapshot::of(sim))));
    }

    fn stop(&mut self) {
        if let Some(rt) = self.runtime.take() {
            self.handle.cancel();
            rt.shutdown_timeout(std::time::Duration::from_secs(2));
        }
    }
}

impl Drop for OpcUaServer {
    fn drop(&mut self) {
        self.stop();
    }
}

impl FaceObserver for OpcUaServer {
    fn start(&mut self, sim: &FaceSim) -> Result<(), OutputError> {
        self.next_k = (sim.time_s() / self.period_s).floor() as u64 + 1;
        self.publish(sim);
        Ok(())
    }

    fn log(&mut self, _sim: &FaceSim) -> Result<(), OutputError> {
        Ok(())
    }

    /// Publishes at the first step at or past k · period (1e-9 s of rounding allowed, so a
    /// period that is a whole number of steps falls on its steps).
    fn step(&mut self, sim: &FaceSim) -> Result<(), OutputError> {
        let t = sim.time_s();
        if t + 1e-9 >= self.next_k as f64 * self.period_s {
            self.publish(sim);
            self.next_k = ((t + 1e-9) / self.period_s).floor() as u64 + 1;
        }
        Ok(())
    }

    fn finish(&mut self, sim: &FaceSim) -> Result<(), OutputError> {
        self.publish(sim);
        Ok(())
    }

    fn input(&mut self) -> Option<FaceInput> {
        self.inputs.try_recv().ok()
    }
}

/// The stack's configuration for `settings`: endpoints, security, users, the node manager.
fn configure(settings: &OpcUaSettings) -> Result<ServerBuilder, OpcUaError> {
    let secure = settings.requires_security();
    let mut builder = ServerBuilder::new()
        .application_name("facetwin")
        .application_uri("urn:facetwin:server")
        .product_uri("urn:facetwin")
        .host(settings.host.clone())
        .port(settings.port)
        .pki_dir(settings.pki_dir.clone())
        .certificate_path("own/cert.der")
        .private_key_path("private/private.pem")
        // made on the first start (also on loopback, where security None does not use it)
        .create_sample_keypair(true)
        .trust_client_certs(false)
        .discovery_urls(vec![settings.url.clone()])
        .diagnostics_enabled(false)
        .with_type_loader(Arc::new(MiningTypeLoader))
        .with_node_manager(simple_node_manager_imports(
            address_space::imports()?,
            "facetwin",
        ));
    let path = settings.path.as_str();
    if secure {
        let file = settings
            .users_file
            .as_deref()
            .ok_or_else(|| OpcUaError::NoUsers {
                url: settings.url.clone(),
            })?;
        let mut ids = Vec::new();
        for (k, u) in read_users(file)?.into_iter().enumerate() {
            let id = format!("user{k}");
            builder =
                builder.add_user_token(id.clone(), ServerUserToken::user_pass(u.name, u.password));
            ids.push(id);
        }
        builder = builder
            .add_endpoint(
                "basic256sha256_sign_encrypt",
                ServerEndpoint::new_basic256sha256_sign_encrypt(path, &ids),
            )
            .default_endpoint("basic256sha256_sign_encrypt");
    } else {
        builder = builder
            .add_endpoint(
                "none",
                ServerEndpoint::new_none(path, &[ANONYMOUS_USER_TOKEN_ID.to_string()]),
            )
            .default_endpoint("none");
    }
    Ok(builder)
}

/// The write callbacks of the alignment inputs (OPC 40569-1): `Offsets` is checked and kept;
/// a new `CurrentSequenceNumber` hands the kept offsets to the face.
fn add_write_callbacks(
    manager: &SimpleNodeManager,
    ids: &NodeIds,
    shields: usize,
    shared: &Arc<Mutex<AlignmentInputs>>,
    to_face: mpsc::Sender<FaceInput>,
) {
    let kept = Arc::clone(shared);
    manager
        .inner()
        .add_write_callback(ids.offsets.clone(), move |value, range| {
            if !matches!(range, NumericRange::None) {
                return StatusCode::BadIndexRangeInvalid;
            }
            match offsets_of(value.value, shields) {
                Ok(offsets) => match kept.lock() {
                    Ok(mut k) => {
                        k.offsets = offsets;
                        StatusCode::Good
                    }
                    Err(_) => StatusCode::BadInternalError,
                },
                Err(status) => status,
            }
        });
    let kept = Arc::clone(shared);
    let to_face = Mutex::new(to_face);
    manager
        .inner()
        .add_write_callback(ids.sequence_number.clone(), move |value, range| {
            if !matches!(range, NumericRange::None) {
                return StatusCode::BadIndexRangeInvalid;
            }
            let Some(Variant::UInt16(n)) = value.value else {
                return StatusCode::BadTypeMismatch;
            };
            let (Ok(mut k), Ok(tx)) = (kept.lock(), to_face.lock()) else {
                return StatusCode::BadInternalError;
            };
            if n == k.sequence_number {
                return StatusCode::Good;
            }
            k.sequence_number = n;
            let input = FaceInput::AlignmentOffsets {
                sequence_number: n,
                offsets: k
                    .offsets
                    .iter()
                    .map(|o| (usize::from(o.shield_number) - 1, o.shield_offset))
                    .collect(),
            };
            // the run has ended when nobody receives
            match tx.send(input) {
                Ok(()) => StatusCode::Good,
                Err(_) => StatusCode::BadInvalidState,
            }
        });
}

/// The offsets of a written `Offsets` value: an array of LongwallShieldOffsetDataType with
/// shield numbers 1 to `shields`, each once, and finite offsets of at most
/// [`MAX_OFFSET_M`].
fn offsets_of(
    value: Option<Variant>,
    shields: usize,
) -> Result<Vec<LongwallShieldOffsetDataType>, StatusCode> {
    let items = match value {
        Some(Variant::Array(a)) => a.values,
        Some(Variant::Empty) | None => Vec::new(),
        Some(_) => return Err(StatusCode::BadTypeMismatch),
    };
    let mut out: Vec<LongwallShieldOffsetDataType> = Vec::new();
    for item in items {
        let Variant::ExtensionObject(eo) = item else {
            return Err(StatusCode::BadTypeMismatch);
        };
        let o = eo
            .inner_as::<LongwallShieldOffsetDataType>()
            .ok_or(StatusCode::BadTypeMismatch)?
            .clone();
        let number_ok = o.shield_number >= 1 && usize::from(o.shield_number) <= shields;
        let offset_ok = o.shield_offset.is_finite() && o.shield_offset.abs() <= MAX_OFFSET_M;
        if !number_ok || !offset_ok || out.iter().any(|p| p.shield_number == o.shield_number) {
            return Err(StatusCode::BadOutOfRange);
        }
        out.push(o);
    }
    Ok(out)
}

/// The server side: copy each new snapshot into the address space (one write lock for all its
/// values, so a client's single Read sees one instant), and echo the alignment inputs.
async fn publish(
    mut rx: watch::Receiver<Option<Arc<FaceSnapshot>>>,
    manager: Arc<SimpleNodeManager>,
    handle: ServerHandle,
    ids: NodeIds,
    shared: Arc<Mutex<AlignmentInputs>>,
) {
    let subscriptions = handle.subscriptions().clone();
    while rx.changed().await.is_ok() {
        let Some(snap) = rx.borrow_and_update().clone() else {
            continue;
        };
        let now = DateTime::now();
        let mut values: Vec<(&NodeId, DataValue)> = Vec::with_capacity(8 + 10 * ids.shields.len());
        let mut put = |id, v: Variant| values.push((id, DataValue::new_at(v, now)));
        put(&ids.simulated_time, snap.time_s.into());
        put(&ids.shield_advance_state, snap.shield_advance_state.into());
        put(&ids.afc_push_state, snap.afc_push_state.into());
        put(&ids.shearer_position, snap.shearer_position_m.into());
        put(&ids.shearer_direction, snap.shearer_direction.into());
        if let Ok(k) = shared.lock() {
            let eo: Vec<ExtensionObject> = k
                .offsets
                .iter()
                .cloned()
                .map(ExtensionObject::from_message)
                .collect();
            put(&ids.offsets, Variant::from(eo));
            put(&ids.sequence_number, k.sequence_number.into());
        }
        for (s, n) in snap.shields.iter().zip(&ids.shields) {
            let v: [Variant; 10] = [
                s.phase.to_string().into(),
                s.phase_code.into(),
                s.leg_pressures_pa[0].into(),
                s.leg_pressures_pa[1].into(),
                s.ram_stroke_m.into(),
                s.ram_command_v.into(),
                s.tracking_error_m.into(),
                s.line_offsets_m.0.into(),
                s.line_offsets_m.1.into(),
                s.alignment_offset_m.into(),
            ];
            for (id, v) in n.iter().zip(v) {
                put(id, v);
            }
        }
        let values = values.into_iter().map(|(id, v)| (id, None, v));
        if let Err(e) = manager.set_values(&subscriptions, values) {
            tracing::warn!("OPC UA snapshot at {:.3} s not published: {e}", snap.time_s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn offsets(items: &[(u16, f64)]) -> Option<Variant> {
        let eo: Vec<ExtensionObject> = items
            .iter()
            .map(|&(shield_number, shield_offset)| {
                ExtensionObject::from_message(LongwallShieldOffsetDataType {
                    shield_number,
                    shield_offset,
                })
            })
            .collect();
        Some(Variant::from(eo))
    }

    #[test]
    fn written_offsets_are_kept_only_for_known_shields_once_each_within_half_a_metre() {
        let kept = offsets_of(offsets(&[(1, 0.04), (6, -0.5)]), 6).expect("good");
        assert_eq!(kept.len(), 2);
        assert_eq!((kept[1].shield_number, kept[1].shield_offset), (6, -0.5));
        assert!(offsets_of(offsets(&[]), 6).expect("none").is_empty());
        for bad in [
            vec![(0, 0.01)],
            vec![(7, 0.01)],
            vec![(2, 0.01), (2, 0.02)],
            vec![(3, 0.51)],
            vec![(3, f64::NAN)],
        ] {
            assert_eq!(
                offsets_of(offsets(&bad), 6).map(|_| ()),
                Err(StatusCode::BadOutOfRange),
                "{bad:?}"
            );
        }
        assert_eq!(
            offsets_of(Some(Variant::from(1.0f64)), 6).map(|_| ()),
            Err(StatusCode::BadTypeMismatch)
        );
    }
}
