//! The decision (paper, section 4): [`frontier`] regions, candidate poses ([`sampling`]),
//! their gains ([`gain`]) and score S = l_obj S_obj + l_map S_map + l_dist S_dist
//! ([`scoring`]), the viewing positions that revisit uncertain objects ([`improve`]), and the tour's global
//! layer ([`tour`], [`regions`], [`dormant`] frontiers).

pub mod dormant;
pub mod frontier;
pub mod gain;
pub mod improve;
pub mod regions;
pub mod sampling;
pub mod scoring;
pub mod sweep_plan;
pub mod tour;
