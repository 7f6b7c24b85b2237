//! The tasks and the feature groups of paper D (Table I), in the wire order of
//! [`glance_ipc::GRASP_FEATURE_LAYOUT`].

use std::ops::Range;

use glance_ipc::{GRASP_FEATURE_LAYOUT, GateTask};
use serde::{Deserialize, Serialize};

/// A manipulation task a grasp may serve (paper D, Sec. IV-A).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Task {
    /// Hand-over: transport, a surface or the handle left free for a regrasp.
    HandOver,
    /// Pouring: 90° rotation, the opening left free.
    Pouring,
    /// Dish-washing: 180° rotation, mugs only, placeable upside down.
    DishWashing,
}

impl Task {
    /// All tasks, in [`GateTask`] order.
    pub const ALL: [Task; 3] = [Task::HandOver, Task::Pouring, Task::DishWashing];

    /// The wire id ([`GateTask`]).
    pub fn id(self) -> u32 {
        match self {
            Task::HandOver => GateTask::HAND_OVER,
            Task::Pouring => GateTask::POURING,
            Task::DishWashing => GateTask::DISH_WASHING,
        }
    }

    /// The task with wire id `id`.
    pub fn from_id(id: u32) -> Option<Task> {
        Task::ALL.into_iter().find(|t| t.id() == id)
    }

    /// Name as in CSV columns and reports (`hand_over`, `pouring`, `dish_washing`).
    pub fn column(self) -> &'static str {
        match self {
            Task::HandOver => "hand_over",
            Task::Pouring => "pouring",
            Task::DishWashing => "dish_washing",
        }
    }

    /// Name as the paper writes it.
    pub fn title(self) -> &'static str {
        match self {
            Task::HandOver => "Hand-over",
            Task::Pouring => "Pouring",
            Task::DishWashing => "Dishwashing",
        }
    }
}

/// Which sensing a feature group comes from (paper D, Sec. III).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum FeatureSet {
    /// Object (vision, simulated).
    O,
    /// Action (proprioception): A₁₋₃ planned, A₄ executed.
    A,
    /// Haptic (tactile), executed.
    H,
}

/// One of Table I's feature groups (a BN variable before discretisation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum FeatureGroup {
    /// O₁ object class (categorical: bottle, mug).
    Obcl,
    /// O₂ object dimensions (3).
    Size,
    /// O₃ convexity (1).
    Cvox,
    /// A₁ hand orientation quaternion (4).
    Dir,
    /// A₂ unit grasp position (3).
    Npos,
    /// A₃ radius of the grasp position (1).
    Rad,
    /// A₄ final hand configuration (7 → 2).
    Fcon,
    /// H₁ 2-D pressure distribution per pad (30 → 5).
    IG,
    /// H₂ 2-D pressure centroid per pad (12 → 3).
    IC,
    /// H₃ 3-D pressure distribution (9 → 3).
    PG,
    /// H₄ 3-D pressure centroid (3).
    PC,
    /// H₅ average normal vector (3 → 2).
    ANV,
}

impl FeatureGroup {
    /// All groups, in wire order.
    pub const ALL: [FeatureGroup; 12] = [
        FeatureGroup::Obcl,
        FeatureGroup::Size,
        FeatureGroup::Cvox,
        FeatureGroup::Dir,
        FeatureGroup::Npos,
        FeatureGroup::Rad,
        FeatureGroup::Fcon,
        FeatureGroup::IG,
        FeatureGroup::IC,
        FeatureGroup::PG,
        FeatureGroup::PC,
        FeatureGroup::ANV,
    ];

    fn index(self) -> usize {
        self as usize
    }

    /// Name as in Table I (`obcl`, `npos`, `aNV`, …).
    pub fn name(self) -> &'static str {
        GRASP_FEATURE_LAYOUT[self.index()].0
    }

    /// The group by its Table I name.
    pub fn from_name(name: &str) -> Option<FeatureGroup> {
        FeatureGroup::ALL.into_iter().find(|g| g.name() == name)
    }

    /// Its values in a raw grasp feature vector.
    pub fn range(self) -> Range<usize> {
        let (_, offset, dim) = GRASP_FEATURE_LAYOUT[self.index()];
        offset..offset + dim
    }

    /// Dimension of the raw group (Table I, high D).
    pub fn raw_dim(self) -> usize {
        GRASP_FEATURE_LAYOUT[self.index()].2
    }

    /// Dimension after kernel PCA (Table I, low D); equal to [`Self::raw_dim`] for the
    /// groups the paper does not reduce.
    pub fn reduced_dim(self) -> usize {
        match self {
            FeatureGroup::Fcon => 2,
            FeatureGroup::IG => 5,
            FeatureGroup::IC => 3,
            FeatureGroup::PG => 3,
            FeatureGroup::ANV => 2,
            g => g.raw_dim(),
        }
    }

    /// The sensing it comes from.
    pub fn set(self) -> FeatureSet {
        match self {
            FeatureGroup::Obcl | FeatureGroup::Size | FeatureGroup::Cvox => FeatureSet::O,
            FeatureGroup::Dir | FeatureGroup::Npos | FeatureGroup::Rad | FeatureGroup::Fcon => {
                FeatureSet::A
            }
            _ => FeatureSet::H,
        }
    }

    /// Observed before the grasp is executed (O and A₁₋₃: paper D's partial observation).
    pub fn planned(self) -> bool {
        self.index() < glance_ipc::PLANNED_GROUPS
    }

    /// Whether the number of discrete states is tuned by cross-validation (paper D,
    /// Sec. V-3: {cvox, rad, fcon, iC, aNV}).
    pub fn tuned_states(self) -> bool {
        matches!(
            self,
            FeatureGroup::Cvox
                | FeatureGroup::Rad
                | FeatureGroup::Fcon
                | FeatureGroup::IC
                | FeatureGroup::ANV
        )
    }

    /// Number of discrete states used when not tuned (Table I gives 16 for npos; 5 for the
    /// rest, the paper's most common choice).
    pub fn default_states(self) -> usize {
        match self {
            FeatureGroup::Obcl => 2,
            FeatureGroup::Npos => 16,
            _ => 5,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_follow_the_wire_layout() {
        let mut next = 0;
        for g in FeatureGroup::ALL {
            assert_eq!(g.range().start, next);
            next = g.range().end;
            assert_eq!(FeatureGroup::from_name(g.name()), Some(g));
            assert!(g.reduced_dim() <= g.raw_dim());
        }
        assert_eq!(next, glance_ipc::GRASP_FEATURES);
        assert!(FeatureGroup::Rad.planned() && !FeatureGroup::Fcon.planned());
        for t in Task::ALL {
            assert_eq!(Task::from_id(t.id()), Some(t));
        }
    }
}
