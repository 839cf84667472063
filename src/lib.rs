//! facetwin: a digital twin of a longwall face's hydraulic support group.

pub mod bench;
