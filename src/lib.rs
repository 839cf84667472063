//! facetwin: a digital twin of a longwall face's hydraulic support group.
