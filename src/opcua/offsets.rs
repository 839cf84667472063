//! `LongwallShieldOffsetDataType` (OPC 40560 Mining General §9.1): a shield number and its
//! offset [m], the element of `FaceAlignmentSystemType`'s `Offsets`. Its DataType node and its
//! encodings come with the Mining General NodeSet; this is its value in the stack, and the type
//! loader that decodes it where a client writes it (binary) or a NodeSet holds it (XML).

use opcua::types::{
    BinaryDecodable, BinaryEncodable, Context, DynEncodable, EncodingResult, ExpandedMessageInfo,
    ExpandedNodeId, NodeId, TypeLoader, UaNullable, XmlDecodable, XmlEncodable, XmlType,
};

/// The Mining General namespace, which defines the type.
pub(super) const MINING_GENERAL_URI: &str = "http://opcfoundation.org/UA/Mining/General/";
/// Its DataType node (ns Mining General).
pub(super) const DATA_TYPE_ID: u32 = 3002;
/// Its encodings' nodes.
pub(super) const BINARY_ENCODING_ID: u32 = 5001;
const XML_ENCODING_ID: u32 = 5002;
const JSON_ENCODING_ID: u32 = 5003;

/// One shield's offset, as 40560 defines it: `ShieldNumber` (UInt16) and `ShieldOffset`
/// (Double, m).
#[derive(
    Debug,
    Clone,
    PartialEq,
    Default,
    BinaryEncodable,
    BinaryDecodable,
    XmlEncodable,
    XmlDecodable,
    XmlType,
    UaNullable,
)]
#[allow(non_camel_case_types)]
pub struct LongwallShieldOffsetDataType {
    /// The shield's number (facetwin numbers its shields from 1: shield k is support k − 1).
    pub shield_number: u16,
    /// Its offset [m] (from the face line, > 0 towards the coal).
    pub shield_offset: f64,
}

/// The value type under its own name.
pub type LongwallShieldOffset = LongwallShieldOffsetDataType;

fn mining_general(id: u32) -> ExpandedNodeId {
    ExpandedNodeId::from((NodeId::new(0, id), MINING_GENERAL_URI))
}

impl ExpandedMessageInfo for LongwallShieldOffsetDataType {
    fn full_type_id(&self) -> ExpandedNodeId {
        mining_general(BINARY_ENCODING_ID)
    }
    fn full_json_type_id(&self) -> ExpandedNodeId {
        mining_general(JSON_ENCODING_ID)
    }
    fn full_xml_type_id(&self) -> ExpandedNodeId {
        mining_general(XML_ENCODING_ID)
    }
    fn full_data_type_id(&self) -> ExpandedNodeId {
        mining_general(DATA_TYPE_ID)
    }
}

/// Decodes [`LongwallShieldOffsetDataType`] from its binary and XML encodings.
#[derive(Debug, Clone, Copy)]
pub(super) struct MiningTypeLoader;

impl MiningTypeLoader {
    /// Whether `node_id` is the encoding `id` of Mining General (in `ctx`'s namespaces).
    fn is(node_id: &NodeId, id: u32, ctx: &Context<'_>) -> bool {
        ctx.namespaces().get_index(MINING_GENERAL_URI) == Some(node_id.namespace)
            && node_id.as_u32() == Some(id)
    }
}

impl TypeLoader for MiningTypeLoader {
    fn load_from_xml(
        &self,
        node_id: &NodeId,
        stream: &mut opcua::types::xml::XmlStreamReader<&mut dyn std::io::Read>,
        ctx: &Context<'_>,
        _name: &str,
    ) -> Option<EncodingResult<Box<dyn DynEncodable>>> {
        if !Self::is(node_id, XML_ENCODING_ID, ctx) {
            return None;
        }
        Some(
            <LongwallShieldOffsetDataType as opcua::types::xml::XmlDecodable>::decode(stream, ctx)
                .map(|v| Box::new(v) as Box<dyn DynEncodable>),
        )
    }

    fn load_from_binary(
        &self,
        node_id: &NodeId,
        stream: &mut dyn std::io::Read,
        ctx: &Context<'_>,
        _length: Option<usize>,
    ) -> Option<EncodingResult<Box<dyn DynEncodable>>> {
        if !Self::is(node_id, BINARY_ENCODING_ID, ctx) {
            return None;
        }
        Some(
            <LongwallShieldOffsetDataType as BinaryDecodable>::decode(stream, ctx)
                .map(|v| Box::new(v) as Box<dyn DynEncodable>),
        )
    }
}
