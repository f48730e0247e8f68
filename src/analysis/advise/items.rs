//! The items the advisor toggles: per link, each effect with its cheaper
//! and its richer choice; and the rigid-body mobility test that skips a
//! `rigid` choice the mechanism cannot move with.

use crate::model::{JointKind, Mechanism, Profile, SliderAngle, Theory};
use serde::Serialize;

/// An effect of one link the advisor toggles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Effect {
    /// Rigid body (cheaper) or the flexible beam model (richer).
    Flexible,
    /// Euler–Bernoulli (cheaper) or Timoshenko (richer).
    Shear,
    /// Inextensible (cheaper) or extensible (richer).
    Extensible,
    /// Without (cheaper) or with rotary inertia `ρI ψ̈` (richer).
    RotaryInertia,
}

impl Effect {
    /// The name used in tables and `advice.json`.
    pub fn name(self) -> &'static str {
        match self {
            Effect::Flexible => "flexible",
            Effect::Shear => "shear",
            Effect::Extensible => "extensible",
            Effect::RotaryInertia => "rotary_inertia",
        }
    }
}

/// One link's effect and the flexible theory its richer `flexible` choice
/// takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Toggle {
    /// Index of the link in the model.
    pub link: usize,
    /// The effect.
    pub effect: Effect,
    /// The flexible theory of the link (its own when flexible; Timoshenko,
    /// the checker's default, for a rigid one).
    pub flexible_theory: Theory,
}

impl Toggle {
    /// Whether `m`'s link has the richer choice of this effect.
    pub fn is_rich(&self, m: &Mechanism) -> bool {
        let f = m.links[self.link].fidelity;
        match self.effect {
            Effect::Flexible => f.theory != Theory::Rigid,
            Effect::Shear => f.theory == Theory::Timoshenko,
            Effect::Extensible => f.extensible,
            Effect::RotaryInertia => f.rotary_inertia,
        }
    }

    /// Set this effect of `m`'s link to its richer (`true`) or cheaper
    /// choice. Setting `flexible` keeps the other flags as written; `shear`
    /// leaves a rigid link rigid.
    pub fn set(&self, m: &mut Mechanism, rich: bool) {
        let f = &mut m.links[self.link].fidelity;
        match self.effect {
            Effect::Flexible => {
                f.theory = if rich {
                    self.flexible_theory
                } else {
                    Theory::Rigid
                }
            }
            // a rigid link has no shear to choose
            Effect::Shear if f.theory != Theory::Rigid => {
                f.theory = if rich {
                    Theory::Timoshenko
                } else {
                    Theory::EulerBernoulli
                }
            }
            Effect::Shear => {}
            Effect::Extensible => f.extensible = rich,
            Effect::RotaryInertia => f.rotary_inertia = rich,
        }
    }

    /// The choice's words (`rigid`/`timoshenko`, `on`/`off`).
    pub fn word(&self, rich: bool) -> &'static str {
        match (self.effect, rich) {
            (Effect::Flexible, false) => "rigid",
            (Effect::Flexible, true) | (Effect::Shear, _) => {
                theory_word(if self.effect == Effect::Flexible {
                    self.flexible_theory
                } else if rich {
                    Theory::Timoshenko
                } else {
                    Theory::EulerBernoulli
                })
            }
            (_, true) => "on",
            (_, false) => "off",
        }
    }

    /// The `.mech` property this effect is written in.
    pub fn key(&self) -> &'static str {
        match self.effect {
            Effect::Flexible | Effect::Shear => "model",
            Effect::Extensible => "extensible",
            Effect::RotaryInertia => "rotary_inertia",
        }
    }
}

/// The `.mech` word of a theory.
pub fn theory_word(t: Theory) -> &'static str {
    match t {
        Theory::Rigid => "rigid",
        Theory::EulerBernoulli => "euler_bernoulli",
        Theory::Timoshenko => "timoshenko",
    }
}

/// The toggles of `m`: a rigid link has only `flexible`; a flexible link
/// has `flexible`, `shear`, `extensible` and `rotary_inertia`.
pub fn toggles(m: &Mechanism) -> Vec<Toggle> {
    let mut out = Vec::new();
    for (i, l) in m.links.iter().enumerate() {
        let flexible_theory = match l.fidelity.theory {
            Theory::Rigid => Theory::Timoshenko,
            t => t,
        };
        let effects: &[Effect] = if l.fidelity.theory == Theory::Rigid {
            &[Effect::Flexible]
        } else {
            &[
                Effect::Flexible,
                Effect::Shear,
                Effect::Extensible,
                Effect::RotaryInertia,
            ]
        };
        out.extend(effects.iter().map(|&effect| Toggle {
            link: i,
            effect,
            flexible_theory,
        }));
    }
    out
}

/// Why link `link` of `m` cannot be rigid, or `None` when it can: with it
/// and every link already rigid in `m` treated as rigid bodies (a flexible
/// link transmits no kinematic constraint), the group of rigid bodies it
/// belongs to has a Grübler count `3 n − Σ c ≤ 0` while attached to ground
/// — it cannot move, so the motion the mechanism makes needs the link's
/// flexibility (a clamped blade, a locked chain). Constraint counts: pin 2
/// and clamp 3 per extra rigid body in the joint; ground revolute 2, ground
/// clamp 3 (2 when it prescribes a rotation: that drives the group), ground
/// slider 1 (revolute) or 2 (clamped).
pub fn rigid_blocked(m: &Mechanism, link: usize) -> Option<String> {
    let rigid = |i: usize| i == link || m.links[i].fidelity.theory == Theory::Rigid;
    let n = m.links.len();
    // union-find over rigid links joined by link–link joints
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for j in &m.joints {
        if j.kind.is_ground() {
            continue;
        }
        let members: Vec<usize> = j
            .ends
            .iter()
            .map(|e| e.link.index())
            .filter(|&i| rigid(i))
            .collect();
        for w in members.windows(2) {
            let (a, b) = (root(&mut parent, w[0]), root(&mut parent, w[1]));
            parent[a] = b;
        }
    }
    let group = root(&mut parent, link);
    let in_group: Vec<usize> = (0..n)
        .filter(|&i| rigid(i) && root(&mut parent, i) == group)
        .collect();
    let mut constraints = 0i64;
    let mut grounded = Vec::new();
    for j in &m.joints {
        let members: Vec<usize> = j
            .ends
            .iter()
            .map(|e| e.link.index())
            .filter(|i| in_group.contains(i))
            .collect();
        if members.is_empty() {
            continue;
        }
        let k = members.len() as i64;
        let c = match &j.kind {
            JointKind::Pin => 2 * (k - 1),
            JointKind::Clamp => 3 * (k - 1),
            JointKind::GroundRevolute { .. } => 2 * k,
            // a prescribed rotation drives the clamp: it moves the group
            JointKind::GroundClamp { rotation, .. } => match rotation {
                Profile::Constant(_) => 3 * k,
                _ => 2 * k,
            },
            JointKind::GroundSlider { angle, .. } => match angle {
                SliderAngle::Revolute => k,
                SliderAngle::Clamped => 2 * k,
            },
            JointKind::GroundGuide => k,
        };
        if j.kind.is_ground() {
            grounded.push(j.name.clone());
        }
        constraints += c;
    }
    let mobility = 3 * in_group.len() as i64 - constraints;
    if grounded.is_empty() || mobility > 0 {
        return None;
    }
    let names: Vec<&str> = in_group.iter().map(|&i| m.links[i].name.as_str()).collect();
    Some(if names.len() == 1 {
        format!(
            "a rigid `{}` cannot move: held by {} (mobility {mobility}); the motion needs its flexibility",
            names[0],
            grounded.join(", ")
        )
    } else {
        format!(
            "the rigid chain {} would be locked (held by {}, mobility {mobility}); the motion needs the link's flexibility",
            names.join("–"),
            grounded.join(", ")
        )
    })
}
