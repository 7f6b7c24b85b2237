//! Paper D's grasp dataset from the simulator (Bekiroglu et al., "A Probabilistic Framework
//! for Task-Oriented Grasp Stability Assessment", Sec. IV, Fig. 1–3, Tab. I).
//!
//! The pipeline per hypothesis (paper D, Fig. 1):
//!
//! 1. [`objects`]: one of the seven objects (three bottles, four mugs) or a user's mesh;
//! 2. [`sampler`]: a hypothesis (approach direction, target, roll) in place of the planner;
//! 3. [`execute`]: the planned grasp (approach until contact, close; a draw that does not
//!    close on the object is drawn again, as a planner would) and the "real" one, from the
//!    planned pose with Gaussian pose noise (0.4–1.1 cm, Sec. IV-A; largest in the table
//!    plane);
//! 4. [`labels`]: the tutor's geometric constraint T_sim on the planned grasp;
//! 5. [`stability`]: transport, 90° and 180° rotation of the executed grasp against friction
//!    limits (paper B's soft-finger model) and the grip force; T = T_sim ∧ stable;
//! 6. [`features`]: Table I's O, A, H features;
//! 7. [`dataset`]: parallel, seed-deterministic generation with more hypotheses on mugs
//!    (`DatasetParams::class_weights`), task balancing; [`csv`]: export and import.
//!
//! # CSV schema
//!
//! Header line, then one grasp per line, comma-separated, unquoted, numbers in Rust's
//! shortest round-trip form (so a round trip is exact):
//!
//! | columns | meaning |
//! |---|---|
//! | `obcl` | 0 bottle, 1 mug |
//! | `size_0..2` | bounding-box extents x, y, z (m) |
//! | `cvox` | volume / convex-hull volume |
//! | `dir_0..3` | planned hand orientation in the object frame, quaternion x, y, z, w (w ≥ 0) |
//! | `npos_0..2`, `rad` | planned palm centre relative to the object centre: unit vector and length (m) |
//! | `fcon_0..6` | executed joints: spread (always 0), then thumb, upper, lower finger: proximal, distal (rad) |
//! | `iG_0..29` | per pad (thumb prox., thumb dist., upper prox., upper dist., lower prox., lower dist.): centroid col, row and central moments col², col·row, row² (cells) |
//! | `iC_0..11` | per pad: centroid col, row (cells) |
//! | `pG_0..8` | wrist-frame pressure mean x, y, z (m) and central moments xx, xy, xz, yy, yz, zz (m²) |
//! | `pC_0..2` | wrist-frame pressure centroid (m) |
//! | `aNV_0..2` | Σ τᵢ rᵢ (wrist frame) |
//! | `n_pads`, `n_cells` | touched pads and cells in the execution (untouched pads have zero iG/iC) |
//! | `object`, `hypothesis` | object name and hypothesis index (its RNG stream) |
//! | `hand_over`, `pouring`, `dish_washing` | final task labels T (0/1) |
//! | `geom_hand_over`, `geom_pouring`, `geom_dish_washing` | geometric constraints T_sim (0/1) |
//! | `stable_tr`, `stable_r90`, `stable_r180` | stability of transport, 90°, 180° rotation (0/1) |
//! | `margin_tr`, `margin_r90`, `margin_r180` | stability margins 1 − t (t: fraction of the grip force needed; −1 floor) |
//!
//! O and A₁₋₃ come from the planned (clean) grasp; A₄ (`fcon`) and H from the noisy
//! execution, as in paper D (Tab. I: "T, O, A₁,₂,₃ are from the simulation, A₄ and H are from
//! the real robot").

pub mod csv;
pub mod dataset;
pub mod execute;
pub mod features;
pub mod labels;
mod lp;
pub mod objects;
pub mod sampler;
pub mod stability;

#[cfg(test)]
mod tests;
