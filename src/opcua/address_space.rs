//! The server's address space: the Mining NodeSets imported at run time, the face's instances
//! of their types, and the facetwin namespace of the shields (node map in `docs/opcua.md`).
//!
//! Every instance node is in the facetwin namespace with a string id ("Face.…"); browse names
//! are those of the type's members (in the Mining, DI or facetwin namespaces).

use super::error::OpcUaError;
use super::offsets::{MiningTypeLoader, BINARY_ENCODING_ID, DATA_TYPE_ID, MINING_GENERAL_URI};
use opcua::nodes::{
    AccessLevel, ImportedItem, NodeSet2Import, NodeSetImport, NodeType, ObjectBuilder,
    ReferenceDirection, VariableBuilder,
};
use opcua::server::address_space::AddressSpace;
use opcua::types::{
    DataTypeDefinition, DataTypeId, EUInformation, ExtensionObject, LocalizedText, NodeId,
    NodeSetNamespaceMapper, QualifiedName, ReferenceTypeId, Variant,
};
use std::sync::Arc;

/// The facetwin namespace: the face's instances and the shields' variables.
pub const FACETWIN_URI: &str = "urn:facetwin:face";
/// DI (OPC 10000-100): ParameterSet and the identification properties.
pub(super) const DI_URI: &str = "http://opcfoundation.org/UA/DI/";
/// OPC 40565-2.
pub(super) const RSS_URI: &str =
    "http://opcfoundation.org/UA/Mining/DevelopmentSupport/RoofSupportSystem/";
/// OPC 40567-2.
pub(super) const FAS_URI: &str =
    "http://opcfoundation.org/UA/Mining/PELOServices/FaceAlignmentSystem/";
/// OPC 40561-2.
pub(super) const SL_URI: &str = "http://opcfoundation.org/UA/Mining/Extraction/ShearerLoader/";

/// The vendored NodeSets, in the order they depend on each other.
const NODESETS: [(&str, &str); 6] = [
    (
        "Opc.Ua.Di.NodeSet2.xml",
        include_str!("../../assets/opcua/Opc.Ua.Di.NodeSet2.xml"),
    ),
    (
        "Opc.Ua.Machinery.NodeSet2.xml",
        include_str!("../../assets/opcua/Opc.Ua.Machinery.NodeSet2.xml"),
    ),
    (
        "Opc.Ua.Mining.General.NodeSet2.xml",
        include_str!("../../assets/opcua/Opc.Ua.Mining.General.NodeSet2.xml"),
    ),
    (
        "Opc.Ua.Mining.DevelopmentSupport.RoofSupportSystem.NodeSet2.xml",
        include_str!(
            "../../assets/opcua/Opc.Ua.Mining.DevelopmentSupport.RoofSupportSystem.NodeSet2.xml"
        ),
    ),
    (
        "Opc.Ua.Mining.PELOServices.FaceAlignmentSystem.NodeSet2.xml",
        include_str!(
            "../../assets/opcua/Opc.Ua.Mining.PELOServices.FaceAlignmentSystem.NodeSet2.xml"
        ),
    ),
    (
        "Opc.Ua.Mining.Extraction.ShearerLoader.NodeSet2.xml",
        include_str!("../../assets/opcua/Opc.Ua.Mining.Extraction.ShearerLoader.NodeSet2.xml"),
    ),
];

/// One NodeSet2 file imported with the stack's importer, owning only its own model's
/// namespace (the importer's own registration also claims, and announces on stdout, every
/// namespace the file mentions).
struct ModelImport {
    inner: NodeSet2Import,
    /// The file's namespace URIs in its order: its own model first.
    uris: Vec<String>,
}

impl NodeSetImport for ModelImport {
    fn register_namespaces(&self, namespaces: &mut NodeSetNamespaceMapper) {
        // index k + 1 in the file is its k-th URI (index 0 is the OPC UA namespace)
        for (k, uri) in self.uris.iter().enumerate() {
            namespaces.add_namespace(uri, k as u16 + 1);
        }
    }

    fn get_own_namespaces(&self) -> Vec<String> {
        self.uris.first().cloned().into_iter().collect()
    }

    fn load<'a>(
        &'a self,
        namespaces: &'a NodeSetNamespaceMapper,
    ) -> Box<dyn Iterator<Item = ImportedItem> + 'a> {
        self.inner.load(namespaces)
    }
}

/// The facetwin namespace: no nodes of its own in a file, its instances are added after.
struct FacetwinNamespace;

impl NodeSetImport for FacetwinNamespace {
    fn register_namespaces(&self, namespaces: &mut NodeSetNamespaceMapper) {
        namespaces.add_namespace(FACETWIN_URI, 1);
    }

    fn get_own_namespaces(&self) -> Vec<String> {
        vec![FACETWIN_URI.to_string()]
    }

    fn load<'a>(
        &'a self,
        _namespaces: &'a NodeSetNamespaceMapper,
    ) -> Box<dyn Iterator<Item = ImportedItem> + 'a> {
        Box::new(std::iter::empty())
    }
}

/// `xml` with the blanks inside its `<…ByteString>` values taken out: the NodeSets wrap their
/// base64 type dictionaries over lines, which the stack's XML reader takes for invalid base64
/// (a warning per dictionary, the value dropped).
fn compact_byte_strings(xml: &str) -> String {
    let mut out = String::with_capacity(xml.len());
    let mut rest = xml;
    // a `<ByteString` or `<prefix:ByteString` start tag
    let next_tag = |r: &str| {
        r.match_indices("ByteString").map(|(i, _)| i).find(|&i| {
            r[..i]
                .chars()
                .next_back()
                .is_some_and(|c| c == '<' || c == ':')
        })
    };
    while let Some(i) = next_tag(rest) {
        // the start tag's end, then the value up to the next tag
        let Some(gt) = rest[i..].find('>').map(|g| i + g + 1) else {
            break;
        };
        let end = rest[gt..].find('<').map_or(rest.len(), |e| gt + e);
        // and past the tag that ends the value
        let after = rest[end..].find('>').map_or(rest.len(), |e| end + e + 1);
        out.push_str(&rest[..gt]);
        out.extend(rest[gt..end].chars().filter(|c| !c.is_whitespace()));
        out.push_str(&rest[end..after]);
        rest = &rest[after..];
    }
    out.push_str(rest);
    out
}

/// The imports of the node manager: the vendored NodeSets, then the facetwin namespace.
pub(super) fn imports() -> Result<Vec<Box<dyn NodeSetImport>>, OpcUaError> {
    let mut out: Vec<Box<dyn NodeSetImport>> = Vec::new();
    for (file, xml) in NODESETS {
        let xml = compact_byte_strings(xml);
        let mut inner =
            NodeSet2Import::new_str("en", &xml, Vec::new()).map_err(|e| OpcUaError::NodeSet {
                file,
                why: e.to_string(),
            })?;
        inner.add_type_loader(Arc::new(MiningTypeLoader));
        let uris = inner.get_own_namespaces();
        if uris.is_empty() {
            return Err(OpcUaError::NodeSet {
                file,
                why: "no NamespaceUris".to_string(),
            });
        }
        out.push(Box::new(ModelImport { inner, uris }));
    }
    out.push(Box::new(FacetwinNamespace));
    Ok(out)
}

/// Give LongwallShieldOffsetDataType's StructureDefinition its DefaultEncodingId (its "Default
/// Binary" encoding node). The stack's NodeSet2 import (async-opcua-nodes 0.19.0) matches a
/// DataType's HasEncoding target, resolved to the server's namespace index, against the
/// encoding nodes' ids as the file writes them (`ns=1;i=5001`), so it finds the default
/// encoding only where the two indices agree; clients that build the structure from its
/// definition (Python asyncua) then encode it with a null type id.
pub(super) fn set_default_encoding(space: &mut AddressSpace, ns: Namespaces) {
    let data_type = NodeId::new(ns.mining, DATA_TYPE_ID);
    if let Some(NodeType::DataType(dt)) = space.find_mut(&data_type) {
        if let Some(DataTypeDefinition::Structure(mut def)) = dt.data_type_definition().cloned() {
            if def.default_encoding_id.is_null() {
                def.default_encoding_id = NodeId::new(ns.mining, BINARY_ENCODING_ID);
                dt.set_data_type_definition(Some(DataTypeDefinition::Structure(def)));
            }
        }
    }
}

/// Namespace indices of the server.
#[derive(Debug, Clone, Copy)]
pub(super) struct Namespaces {
    pub(super) facetwin: u16,
    pub(super) di: u16,
    pub(super) mining: u16,
    pub(super) rss: u16,
    pub(super) fas: u16,
    pub(super) sl: u16,
}

impl Namespaces {
    /// The indices `index` gives each URI.
    pub(super) fn resolve(index: impl Fn(&str) -> Option<u16>) -> Result<Self, OpcUaError> {
        let get = |uri: &str| {
            index(uri).ok_or_else(|| OpcUaError::Server(format!("namespace {uri} not loaded")))
        };
        Ok(Self {
            facetwin: get(FACETWIN_URI)?,
            di: get(DI_URI)?,
            mining: get(MINING_GENERAL_URI)?,
            rss: get(RSS_URI)?,
            fas: get(FAS_URI)?,
            sl: get(SL_URI)?,
        })
    }
}

/// The node ids of everything the server updates or a client writes.
#[derive(Debug, Clone)]
pub(super) struct NodeIds {
    pub(super) simulated_time: NodeId,
    pub(super) shield_advance_state: NodeId,
    pub(super) afc_push_state: NodeId,
    pub(super) shearer_position: NodeId,
    pub(super) shearer_direction: NodeId,
    pub(super) sequence_number: NodeId,
    pub(super) offsets: NodeId,
    /// Per shield, in [`SHIELD_VARIABLES`] order.
    pub(super) shields: Vec<[NodeId; SHIELD_VARIABLES.len()]>,
}

/// The facetwin variables of each shield: browse name, data type, description.
pub(super) const SHIELD_VARIABLES: [(&str, DataTypeId, &str); 10] = [
    (
        "Phase",
        DataTypeId::String,
        "set, setting, lowering, pulling or pushing",
    ),
    (
        "PhaseCode",
        DataTypeId::Byte,
        "the phase as face_timeseries.csv codes it: 0 set, 1 setting, 2 lowering, 3 pulling, 4 pushing",
    ),
    ("Leg0Pressure_Pa", DataTypeId::Double, "leg 0's cap-side pressure [Pa]"),
    ("Leg1Pressure_Pa", DataTypeId::Double, "leg 1's cap-side pressure [Pa]"),
    ("RamStroke_m", DataTypeId::Double, "the ram's stroke [m]"),
    ("RamCommand_V", DataTypeId::Double, "the ram's valve command [V]"),
    (
        "TrackingError_m",
        DataTypeId::Double,
        "the ram's tracking error, stroke − reference, e = q − r [m]",
    ),
    (
        "BaseOffset_m",
        DataTypeId::Double,
        "the base against the face line: the line it was built on, one step on per advance [m], > 0 towards the coal",
    ),
    (
        "PanOffset_m",
        DataTypeId::Double,
        "the pan against the face line, one step on per push [m], > 0 towards the coal",
    ),
    (
        "AlignmentOffset_m",
        DataTypeId::Double,
        "the face alignment's offset in force for the shield's current or last advance [m]",
    ),
];

/// BaseDataVariableType, PropertyType, AnalogUnitType, BaseObjectType, FolderType.
const BASE_DATA_VARIABLE: u32 = 63;
const PROPERTY: u32 = 68;
const ANALOG_UNIT: u32 = 17570;
const BASE_OBJECT: u32 = 58;
const FOLDER: u32 = 61;
/// MiningEquipmentIdentificationType (Mining General).
const MINING_IDENTIFICATION: u32 = 1003;

/// Adds the face's nodes to an address space.
struct Builder<'a> {
    space: &'a mut AddressSpace,
    ns: Namespaces,
}

impl Builder<'_> {
    fn id(&self, s: &str) -> NodeId {
        NodeId::new(self.ns.facetwin, s.to_string())
    }

    /// An object `id` (facetwin) named `browse`, `reference` of `parent`, of type `type_id`.
    fn object(
        &mut self,
        id: &str,
        browse: QualifiedName,
        parent: &NodeId,
        reference: ReferenceTypeId,
        type_id: NodeId,
    ) -> NodeId {
        let node = self.id(id);
        let name = browse.name.to_string();
        ObjectBuilder::new(&node, browse, name.as_str())
            .reference(parent.clone(), reference, ReferenceDirection::Inverse)
            .has_type_definition(type_id)
            .insert(self.space);
        node
    }

    /// A read-only variable `id` named `browse`, `reference` of `parent`.
    #[allow(clippy::too_many_arguments)]
    fn variable(
        &mut self,
        id: &str,
        browse: QualifiedName,
        parent: &NodeId,
        reference: ReferenceTypeId,
        type_id: NodeId,
        data_type: NodeId,
        value: Variant,
        description: &str,
    ) -> NodeId {
        let node = self.id(id);
        let name = browse.name.to_string();
        let rank = if matches!(value, Variant::Array(_)) {
            1
        } else {
            -1
        };
        let mut b = VariableBuilder::new(&node, browse, name.as_str())
            .data_type(data_type)
            .value(value)
            .value_rank(rank)
            .access_level(AccessLevel::CURRENT_READ)
            .user_access_level(AccessLevel::CURRENT_READ)
            .reference(parent.clone(), reference, ReferenceDirection::Inverse)
            .has_type_definition(type_id);
        if rank == 1 {
            b = b.array_dimensions(&[0]);
        }
        if !description.is_empty() {
            b = b.description(description);
        }
        b.insert(self.space);
        node
    }

    /// An AnalogUnitType variable in metres with its EngineeringUnits.
    fn metres(&mut self, id: &str, browse: QualifiedName, parent: &NodeId, value: f64) -> NodeId {
        let node = self.variable(
            id,
            browse,
            parent,
            ReferenceTypeId::HasComponent,
            NodeId::new(0, ANALOG_UNIT),
            DataTypeId::Double.into(),
            value.into(),
            "",
        );
        let metre = EUInformation {
            namespace_uri: "http://www.opcfoundation.org/UA/units/un/cefact".into(),
            // UNECE "MTR"
            unit_id: (i32::from(b'M') << 16) | (i32::from(b'T') << 8) | i32::from(b'R'),
            display_name: LocalizedText::new("", "m"),
            description: LocalizedText::new("en", "metre"),
        };
        self.variable(
            &format!("{id}.EngineeringUnits"),
            QualifiedName::new(0, "EngineeringUnits"),
            &node,
            ReferenceTypeId::HasProperty,
            NodeId::new(0, PROPERTY),
            DataTypeId::EUInformation.into(),
            ExtensionObject::from_message(metre).into(),
            "",
        );
        node
    }

    /// A ParameterSet (DI) of `parent`.
    fn parameter_set(&mut self, parent_id: &str, parent: &NodeId) -> NodeId {
        self.object(
            &format!("{parent_id}.ParameterSet"),
            QualifiedName::new(self.ns.di, "ParameterSet"),
            parent,
            ReferenceTypeId::HasComponent,
            NodeId::new(0, BASE_OBJECT),
        )
    }

    /// The MiningEquipmentIdentification add-in of `parent` (Mining General), describing the
    /// twin as `model`.
    /// A Mining machine instance `id` of type `type_id` under the face (organised), with its
    /// MiningEquipmentIdentification (`model`) and its ParameterSet: the instance and the set.
    fn machine(
        &mut self,
        id: &str,
        face: &NodeId,
        type_id: NodeId,
        model: &str,
    ) -> (NodeId, NodeId) {
        let name = id.rsplit('.').next().unwrap_or(id);
        let node = self.object(
            id,
            QualifiedName::new(self.ns.facetwin, name),
            face,
            ReferenceTypeId::Organizes,
            type_id,
        );
        self.identification(id, &node, model);
        let params = self.parameter_set(id, &node);
        (node, params)
    }

    fn identification(&mut self, parent_id: &str, parent: &NodeId, model: &str) {
        let id = format!("{parent_id}.MiningEquipmentIdentification");
        let node = self.object(
            &id,
            QualifiedName::new(self.ns.mining, "MiningEquipmentIdentification"),
            parent,
            ReferenceTypeId::HasAddIn,
            NodeId::new(self.ns.mining, MINING_IDENTIFICATION),
        );
        let text = |s: &str| Variant::from(LocalizedText::new("en", s));
        let string = |s: &str| Variant::from(s.to_string());
        let props = [
            ("DeviceClass", DataTypeId::String, string(model)),
            ("Manufacturer", DataTypeId::LocalizedText, text("facetwin")),
            ("ManufacturerUri", DataTypeId::String, string(FACETWIN_URI)),
            ("Model", DataTypeId::LocalizedText, text(model)),
            (
                "ProductInstanceUri",
                DataTypeId::String,
                string(&format!("{FACETWIN_URI}:{parent_id}")),
            ),
            ("SerialNumber", DataTypeId::String, string("twin")),
        ];
        for (name, data_type, value) in props {
            self.variable(
                &format!("{id}.{name}"),
                QualifiedName::new(self.ns.di, name),
                &node,
                ReferenceTypeId::HasProperty,
                NodeId::new(0, PROPERTY),
                data_type.into(),
                value,
                "",
            );
        }
    }
}

/// What the address space shows of the face besides its snapshots.
#[derive(Debug, Clone, Copy)]
pub(super) struct FaceLayout {
    /// Number of shields.
    pub(super) shields: usize,
    /// A shield's width along the face [m].
    pub(super) shield_width_m: f64,
}

/// Add the face's nodes under Objects; returns the ids the server updates and writes.
pub(super) fn add_face(space: &mut AddressSpace, ns: Namespaces, face: FaceLayout) -> NodeIds {
    let mut b = Builder { space, ns };
    let face_id = b.id("Face");
    ObjectBuilder::new(&face_id, QualifiedName::new(ns.facetwin, "Face"), "Face")
        .description("the longwall face that facetwin simulates")
        .organized_by(NodeId::objects_folder_id())
        .has_type_definition(NodeId::new(0, FOLDER))
        .insert(b.space);
    let simulated_time = b.variable(
        "Face.SimulatedTime_s",
        QualifiedName::new(ns.facetwin, "SimulatedTime_s"),
        &face_id,
        ReferenceTypeId::HasComponent,
        NodeId::new(0, BASE_DATA_VARIABLE),
        DataTypeId::Double.into(),
        0.0f64.into(),
        "the simulated time of the snapshot every other value belongs to [s]",
    );
    let (shield_advance_state, afc_push_state, shields) = add_roof_supports(&mut b, &face_id, face);
    let (sequence_number, offsets) = add_face_alignment(&mut b, &face_id);
    let (shearer_position, shearer_direction) = add_shearer(&mut b, &face_id, face);
    NodeIds {
        simulated_time,
        shield_advance_state,
        afc_push_state,
        shearer_position,
        shearer_direction,
        sequence_number,
        offsets,
        shields,
    }
}

type ShieldIds = Vec<[NodeId; SHIELD_VARIABLES.len()]>;

/// The RoofSupportSystemType instance, its ParameterSet and the facetwin shields.
fn add_roof_supports(
    b: &mut Builder,
    face: &NodeId,
    layout: FaceLayout,
) -> (NodeId, NodeId, ShieldIds) {
    let ns = b.ns;
    let id = "Face.RoofSupportSystem";
    let (rss, params) = b.machine(
        id,
        face,
        NodeId::new(ns.rss, 1002u32),
        "facetwin roof support system twin",
    );
    let state = |b: &mut Builder, name: &str| {
        b.variable(
            &format!("{id}.ParameterSet.{name}"),
            QualifiedName::new(ns.rss, name),
            &params,
            ReferenceTypeId::HasComponent,
            NodeId::new(0, BASE_DATA_VARIABLE),
            NodeId::new(ns.rss, 3002u32),
            0i32.into(),
            "",
        )
    };
    let advance = state(b, "ShieldAdvanceState");
    let push = state(b, "AFCPushState");
    for name in ["ClearanceLeft", "ClearanceRight"] {
        b.metres(
            &format!("{id}.ParameterSet.{name}"),
            QualifiedName::new(ns.rss, name),
            &params,
            0.0,
        );
    }
    b.metres(
        &format!("{id}.ParameterSet.ShieldWidth"),
        QualifiedName::new(ns.rss, "ShieldWidth"),
        &params,
        layout.shield_width_m,
    );
    let folder = b.object(
        &format!("{id}.Shields"),
        QualifiedName::new(ns.facetwin, "Shields"),
        &rss,
        ReferenceTypeId::HasComponent,
        NodeId::new(0, FOLDER),
    );
    let shields = (1..=layout.shields)
        .map(|k| {
            let sid = format!("{id}.Shields.Shield{k:03}");
            let shield = b.object(
                &sid,
                QualifiedName::new(ns.facetwin, format!("Shield{k:03}")),
                &folder,
                ReferenceTypeId::Organizes,
                NodeId::new(0, BASE_OBJECT),
            );
            SHIELD_VARIABLES.map(|(name, data_type, description)| {
                let value = match data_type {
                    DataTypeId::String => Variant::from(String::new()),
                    DataTypeId::Byte => Variant::from(0u8),
                    _ => Variant::from(0.0f64),
                };
                b.variable(
                    &format!("{sid}.{name}"),
                    QualifiedName::new(ns.facetwin, name),
                    &shield,
                    ReferenceTypeId::HasComponent,
                    NodeId::new(0, BASE_DATA_VARIABLE),
                    data_type.into(),
                    value,
                    description,
                )
            })
        })
        .collect();
    (advance, push, shields)
}

/// The FaceAlignmentSystemType instance: the writable alignment inputs.
fn add_face_alignment(b: &mut Builder, face: &NodeId) -> (NodeId, NodeId) {
    let ns = b.ns;
    let id = "Face.FaceAlignmentSystem";
    let (_, params) = b.machine(
        id,
        face,
        NodeId::new(ns.fas, 1002u32),
        "facetwin face alignment stand-in",
    );
    let rw = AccessLevel::CURRENT_READ | AccessLevel::CURRENT_WRITE;
    let seq = b.id(&format!("{id}.ParameterSet.CurrentSequenceNumber"));
    VariableBuilder::new(
        &seq,
        QualifiedName::new(ns.fas, "CurrentSequenceNumber"),
        "CurrentSequenceNumber",
    )
    .description("incremented by the alignment system once its Offsets are written (OPC 40569-1)")
    .data_type(DataTypeId::UInt16)
    .value(0u16)
    .access_level(rw)
    .user_access_level(rw)
    .component_of(params.clone())
    .has_type_definition(NodeId::new(0, BASE_DATA_VARIABLE))
    .insert(b.space);
    let offsets = b.id(&format!("{id}.ParameterSet.Offsets"));
    VariableBuilder::new(&offsets, QualifiedName::new(ns.fas, "Offsets"), "Offsets")
        .description(
            "one LongwallShieldOffsetDataType per shield to move: shield number (from 1) and \
             offset from the face line [m], > 0 towards the coal; taken at each shield's next advance",
        )
        .data_type(NodeId::new(ns.mining, DATA_TYPE_ID))
        .value(Variant::from(Vec::<ExtensionObject>::new()))
        .value_rank(1)
        .array_dimensions(&[0])
        .access_level(rw)
        .user_access_level(rw)
        .component_of(params)
        .has_type_definition(NodeId::new(ns.mining, 2003u32))
        .insert(b.space);
    (seq, offsets)
}

/// The ShearerLoaderType instance: the simulated shearer.
fn add_shearer(b: &mut Builder, face: &NodeId, layout: FaceLayout) -> (NodeId, NodeId) {
    let ns = b.ns;
    let id = "Face.ShearerLoader";
    let (_, params) = b.machine(
        id,
        face,
        NodeId::new(ns.sl, 1006u32),
        "facetwin shearer (its position along the face)",
    );
    let direction = b.variable(
        &format!("{id}.ParameterSet.DrivingDirection"),
        QualifiedName::new(ns.sl, "DrivingDirection"),
        &params,
        ReferenceTypeId::HasComponent,
        NodeId::new(0, BASE_DATA_VARIABLE),
        NodeId::new(ns.sl, 3002u32),
        0i32.into(),
        "STOP, or RIGHT: towards the higher shield numbers",
    );
    let position = b.metres(
        &format!("{id}.ParameterSet.Position"),
        QualifiedName::new(ns.sl, "Position"),
        &params,
        0.0,
    );
    b.metres(
        &format!("{id}.ParameterSet.MaxLength"),
        QualifiedName::new(ns.sl, "MaxLength"),
        &params,
        layout.shields as f64 * layout.shield_width_m,
    );
    for name in ["FloorOffset", "RoofOffset"] {
        b.variable(
            &format!("{id}.ParameterSet.{name}"),
            QualifiedName::new(ns.sl, name),
            &params,
            ReferenceTypeId::HasComponent,
            NodeId::new(ns.mining, 2003u32),
            NodeId::new(ns.mining, DATA_TYPE_ID),
            Variant::from(Vec::<ExtensionObject>::new()),
            "not modelled: empty",
        );
    }
    (position, direction)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_string_values_lose_their_blanks_and_nothing_else_changes() {
        let xml = "<a x=\"1 2\"><uax:ByteString xmlns:uax=\"u\">PG9w\n   YzpU\r\n</uax:ByteString> <b> c </b>";
        assert_eq!(
            compact_byte_strings(xml),
            "<a x=\"1 2\"><uax:ByteString xmlns:uax=\"u\">PG9wYzpU</uax:ByteString> <b> c </b>"
        );
        let xml = "<ByteString>QU\n JD</ByteString><ListOfByteString> x</ListOfByteString>";
        assert_eq!(
            compact_byte_strings(xml),
            "<ByteString>QUJD</ByteString><ListOfByteString> x</ListOfByteString>"
        );
    }

    #[test]
    fn every_vendored_nodeset_parses() {
        assert_eq!(imports().expect("imports").len(), NODESETS.len() + 1);
    }
}
