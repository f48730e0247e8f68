//! The joint and end conditions of a layout as linear rows in the link-end
//! states, for analyses that discretise the links themselves (the
//! linearized modes and stability of [`crate::stability`]) instead of
//! shooting through them.

use super::{Layout, Src};

/// One term `coef · q[comp]` of an end condition, on the state at node
/// `node` (`0` = start, `intervals()` = end) of link plan `plan`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndTerm {
    /// Link plan index.
    pub plan: usize,
    /// Node of the link's grid.
    pub node: usize,
    /// State component (`beam::PSI` … `beam::Y`).
    pub comp: usize,
    /// Coefficient (SI).
    pub coef: f64,
}

/// A joint, end or slider condition: `Σ terms = loads` (the loads are
/// constants of the linearization and are left out).
#[derive(Debug, Clone, PartialEq)]
pub struct EndCondition {
    /// Its residual row in the layout.
    pub row: usize,
    /// The terms.
    pub terms: Vec<EndTerm>,
    /// The residual's scale (SI value of one scaled unit).
    pub scale: f64,
}

impl Layout {
    /// Every residual that is not a segment continuity, as terms in link
    /// node states; `None` if a condition reads a point inside a link or a
    /// found load (the target search of a static layout).
    pub fn end_conditions(&self) -> Option<Vec<EndCondition>> {
        let mut out = Vec::new();
        for (row, eq) in self.eqs.iter().enumerate() {
            if self.residuals[row].kind == "continuity" {
                continue;
            }
            let mut terms = Vec::new();
            for t in &eq.terms {
                let (g, at_end) = match t.src {
                    Src::Start(g) => (g, false),
                    Src::End(g) => (g, true),
                    Src::Point(..) | Src::Found => return None,
                };
                let plan = self.seg_link[g];
                let p = &self.links[plan];
                let local = g - p.first_seg;
                // a defect-form link's terminal segment ends at its start
                let node = if at_end {
                    ((local + 1) * p.per_seg).min(p.intervals())
                } else {
                    local * p.per_seg
                };
                terms.push(EndTerm {
                    plan,
                    node,
                    comp: t.comp,
                    coef: t.coef,
                });
            }
            out.push(EndCondition {
                row,
                terms,
                scale: eq.scale,
            });
        }
        Some(out)
    }
}
