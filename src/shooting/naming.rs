//! Names of the shooting unknowns and residuals, each traced to the
//! declaration it came from: `crank.seg0.start.h` for an unknown,
//! `joint C: force balance x` for a residual (`cmech compile` lists them;
//! failure hints name the unknown or residual of a singular Jacobian).

use super::{Builder, Entry, Equation};
use crate::model::{End, LinkEnd, Mechanism, Origin};
use crate::numerics::beam::NQ;

/// Component names of the state.
pub const COMP: [&str; NQ] = ["psi", "M", "h", "v", "x", "y"];
pub(super) const COMP_KIND: [&str; NQ] = ["angle", "moment", "force", "force", "length", "length"];

pub(super) fn end_name(m: &Mechanism, e: LinkEnd) -> String {
    let n = m.links.get(e.link.index()).map_or("?", |l| l.name.as_str());
    match e.end {
        End::Start => format!("{n}.start"),
        End::End => format!("{n}.end"),
    }
}

impl Builder<'_> {
    pub(super) fn unknowns(&mut self) {
        for p in &self.lay.links {
            for s in 0..p.segments {
                // a defect-form link's terminal segment: its end state
                let at = if p.defect && s + 1 == p.segments {
                    "end".to_string()
                } else {
                    format!("seg{s}.start")
                };
                for (c, comp) in COMP.iter().enumerate() {
                    self.lay.unknowns.push(Entry {
                        name: format!("{}.{at}.{comp}", p.name),
                        kind: COMP_KIND[c],
                        scale: p.scale[c],
                        origin: Origin::Link(p.link),
                    });
                }
            }
        }
    }

    pub(super) fn push(&mut self, name: String, kind: &'static str, origin: Origin, eq: Equation) {
        self.lay.residuals.push(Entry {
            name,
            kind,
            scale: eq.scale,
            origin,
        });
        self.lay.eqs.push(eq);
    }
}
