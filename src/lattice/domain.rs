//! A domain: the parts a scenario's lattice is made of and how they connect across the
//! centreline, and the loads placed on its grains.

use super::{Extent, HighEnd, LowEnd, Part};
use crate::rules::{Force, LatticeShape};
use crate::scenario::{Centreline, Construction, LatticeSpec, Sides, Symmetry, Valid};

/// A domain: its parts and how they connect.
#[derive(Clone, Debug)]
pub struct Domain {
    /// One part (slab) or two (wedge: right, then mirrored left), or one aliased part (half).
    pub parts: Vec<Part>,
    /// Partner of each part across the centreline.
    pub partner: Vec<usize>,
    /// Half domain: part 0 is its own mirror image.
    pub aliased: bool,
    /// Number of grain layers.
    pub layers: usize,
    /// `tan φw` of frictional side walls (None: rigid walls, or no walls).
    pub wall_tan: Option<f64>,
    /// The centreline junction (`lattice.centreline` of a wedge; linear elsewhere).
    pub centreline: Centreline,
}

fn mirrored_shape(s: LatticeShape) -> LatticeShape {
    // Bonds end at dx_b = drift + offset_b * spacing. Reflecting them (dx -> -dx) and re-sorting
    // gives drift' = spacing - drift for offsets {-1, 0} and drift' = -drift for {-1, 0, 1}.
    let two_bonds = s.bond_dx[2] == 0.0 && s.bond_dx[1] > s.bond_dx[0];
    if two_bonds {
        LatticeShape {
            spacing: s.spacing,
            drift: s.spacing - s.drift,
            bond_dx: [-s.bond_dx[1], -s.bond_dx[0], 0.0],
        }
    } else {
        LatticeShape {
            spacing: s.spacing,
            drift: -s.drift,
            bond_dx: [-s.bond_dx[2], -s.bond_dx[1], -s.bond_dx[0]],
        }
    }
}

impl Domain {
    /// Lay out the domain a valid scenario asks for: its lattice, with the lattice shape of its
    /// nominal rule (found when the scenario was validated).
    pub fn new(sc: &Valid) -> Domain {
        Domain::with_shape(&sc.lattice, sc.shape())
    }

    /// Lay out the domain of a (validated) lattice whose rule has the lattice shape `shape`.
    pub fn with_shape(lattice: &LatticeSpec, shape: LatticeShape) -> Domain {
        let half = lattice.symmetry() == Symmetry::Half;
        match lattice {
            LatticeSpec::Slab {
                width,
                layers,
                sides,
                silo,
                ..
            } => {
                let s = shape.spacing;
                let x_off = -0.5 * (*width as f64 - 1.0) * s;
                let l = *width as f64 * s;
                let cap = silo.heap.map(|h| h.surface_slope);
                let wall_tan = silo.wall_tan();
                match sides {
                    Sides::Periodic => Domain {
                        parts: vec![Part {
                            shape,
                            x_off,
                            mirrored: false,
                            extent: Extent::Periodic { width: *width },
                            low: LowEnd::Wall,
                            high: HighEnd::Wall,
                            band: None,
                        }],
                        partner: vec![0],
                        aliased: false,
                        layers: *layers,
                        wall_tan: None,
                        centreline: Centreline::Linear,
                    },
                    Sides::Walls if silo.construction() == Construction::Poured && !half => {
                        // poured from a point on the centreline: the rule in the right half,
                        // its mirror image in the left (stored mirrored), as in a wedge
                        let right = Part {
                            shape,
                            x_off,
                            mirrored: false,
                            extent: Extent::Box {
                                xmin: -0.5 * l,
                                xmax: 0.5 * l,
                                from_centre: true,
                                cap,
                            },
                            low: LowEnd::Centre,
                            high: HighEnd::Wall,
                            band: None,
                        };
                        Domain {
                            parts: vec![
                                right,
                                Part {
                                    mirrored: true,
                                    ..right
                                },
                            ],
                            partner: vec![1, 0],
                            aliased: false,
                            layers: *layers,
                            wall_tan,
                            centreline: Centreline::Linear,
                        }
                    }
                    Sides::Walls => Domain {
                        parts: vec![Part {
                            shape,
                            x_off,
                            mirrored: false,
                            extent: Extent::Box {
                                xmin: -0.5 * l,
                                xmax: 0.5 * l,
                                from_centre: half,
                                cap,
                            },
                            low: if half { LowEnd::Centre } else { LowEnd::Wall },
                            high: HighEnd::Wall,
                            band: None,
                        }],
                        partner: vec![0],
                        aliased: half,
                        layers: *layers,
                        wall_tan,
                        centreline: Centreline::Linear,
                    },
                }
            }
            LatticeSpec::Wedge {
                layers,
                surface_slope,
                construction,
                centreline,
                ..
            } => {
                let right = Part {
                    shape,
                    x_off: 0.0,
                    mirrored: false,
                    extent: Extent::Wedge {
                        chi: *surface_slope,
                    },
                    low: LowEnd::Centre,
                    high: HighEnd::FreeSurface,
                    band: None,
                };
                if half {
                    return Domain {
                        parts: vec![right],
                        partner: vec![0],
                        aliased: true,
                        layers: *layers,
                        wall_tan: None,
                        centreline: *centreline,
                    };
                }
                let left_shape = match construction {
                    Construction::Poured => shape,
                    Construction::Sieved => mirrored_shape(shape),
                };
                let left = Part {
                    shape: left_shape,
                    mirrored: true,
                    ..right
                };
                Domain {
                    parts: vec![right, left],
                    partner: vec![1, 0],
                    aliased: false,
                    layers: *layers,
                    wall_tan: None,
                    centreline: *centreline,
                }
            }
        }
    }

    /// Number of grains in the full domain (centre grains counted once).
    pub fn grains(&self) -> f64 {
        let mut g = 0.0;
        for n in 0..self.layers {
            g += self.layer_grains(n);
        }
        g
    }

    /// Grains of one layer in the full domain.
    pub(crate) fn layer_grains(&self, n: usize) -> f64 {
        let mut g = 0.0;
        for p in &self.parts {
            let r = p.row(n);
            g += r.len() as f64 - if r.centre { 0.5 } else { 0.0 };
        }
        if self.aliased {
            2.0 * g
        } else {
            g
        }
    }
}

/// A load on one grain copy: layer, part, lattice index, force in own coordinates, and whether
/// it arrives through the grain's upper contacts (added to its incident force) rather than as
/// extra weight (added to its own load).
#[derive(Clone, Copy, Debug)]
pub(crate) struct PlacedLoad {
    pub(crate) layer: usize,
    pub(crate) part: usize,
    pub(crate) site: i64,
    pub(crate) force: Force,
    pub(crate) contacts: bool,
}
