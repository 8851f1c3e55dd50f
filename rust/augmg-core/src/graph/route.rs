//! Two-part transitions A -> w -> B (AugMG, thesis §5.2.5): an ordinary blend from A into
//! clip w, frames of w played as they are (through the reference pose), an ordinary blend
//! from w into B. The graph gets one edge per route, from A's departure node to B's
//! arrival node.

use super::structure::Node;
use super::transitions::Transition;

/// The cost terms of a route (see `augment` for how they are chosen).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RouteCost {
    /// D(A_i -> w_{z0}): the first blend's windowed distance.
    pub enter: f64,
    /// D(w_{z2} -> B_j): the second blend's windowed distance.
    pub leave: f64,
    /// lambda * (x + y) / fps with x = z - z0, y = z2 - z.
    pub responsiveness: f64,
    /// The 2D match cost of the reference frame (reported; weighted into `total` by the
    /// search's `match_weight`).
    pub match_cost: f64,
    /// The enhanced distance the route was ranked by.
    pub total: f64,
}

/// A two-part transition. With window k, `first` blends A frames i-k+1..=i with w frames
/// z0-k..z0-1 (so `first.j = z0 - k`), w plays z0..z2-1, and `second` blends w frames
/// z2..z2+k-1 with B frames j..j+k-1 (so `second.i = z2 + k - 1`). `second`'s alignment is
/// relative to w, so the placements chain: B is placed by place_w then second.alignment.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Route {
    /// Label ids of the change the route makes (A at the departure, B at the arrival).
    pub from_label: u32,
    pub to_label: u32,
    /// The reference point: the frame of w that matched the annotated 2D pose.
    pub reference: Node,
    pub first: Transition,
    pub second: Transition,
    pub cost: RouteCost,
}

impl Route {
    /// Clip w.
    pub fn via(&self) -> usize {
        self.reference.clip
    }

    /// Enhancement node z0: the first w frame after the first blend.
    pub fn enter(&self, window: usize) -> usize {
        self.first.j + window
    }

    /// Enhancement node z2: the first w frame of the second blend.
    pub fn leave(&self, window: usize) -> usize {
        self.second.i + 1 - window
    }

    /// Frames the route plays: two blends and z2 - z0 frames of w.
    pub fn frames(&self, window: usize) -> usize {
        2 * window + self.leave(window) - self.enter(window)
    }

    /// Output frame (from the start of the route) that plays the reference pose:
    /// k + x with x = z - z0.
    pub fn reference_offset(&self, window: usize) -> usize {
        window + self.reference.frame - self.enter(window)
    }

    /// The graph node the route leaves from: A's first blended frame i-k+1.
    pub fn departure(&self, window: usize) -> Node {
        Node {
            clip: self.first.from_clip,
            frame: self.first.i + 1 - window,
        }
    }

    /// The graph node the route arrives at: B's frame j+k, the first after the blend.
    pub fn arrival(&self, window: usize) -> Node {
        Node {
            clip: self.second.to_clip,
            frame: self.second.j + window,
        }
    }

    /// Label id of output frame `f`: A before the reference pose, B from it on (the w
    /// frames belong to the A -> B change, not to w's own label).
    pub fn label(&self, f: usize, window: usize) -> u32 {
        if f < self.reference_offset(window) {
            self.from_label
        } else {
            self.to_label
        }
    }
}

/// A route added to a graph, with the id it keeps until discarded.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AugmentedTransition {
    pub id: u32,
    pub route: Route,
}
